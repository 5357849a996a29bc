cbtrl_add_library(cbtrl_training_warehouse
  SOURCES src/environment.cpp src/figures.cpp src/summary_table.cpp
  PUBLIC_DEPS cbtrl::training
  PRIVATE_DEPS cbtrl::env_warehouse cbtrl::report)
add_library(cbtrl::training_warehouse ALIAS cbtrl_training_warehouse)
