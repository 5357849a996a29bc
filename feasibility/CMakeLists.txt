# The feasibility trainer: the growing dataset and one estimator per constraint.
cbtrl_add_library(cbtrl_feasibility
  SOURCES src/feasibility_trainer.cpp src/transition_log.cpp
  PUBLIC_DEPS cbtrl::rl cbtrl::analysis)
add_library(cbtrl::feasibility ALIAS cbtrl_feasibility)
