cbtrl_add_library(cbtrl_environments
  SOURCES src/registered_environments.cpp
  PUBLIC_DEPS cbtrl::training
  PRIVATE_DEPS cbtrl::training_goal_reach_2d cbtrl::training_warehouse)
add_library(cbtrl::environments ALIAS cbtrl_environments)
