cbtrl_add_library(cbtrl_training_goal_reach_2d
  SOURCES src/environment.cpp src/figures.cpp src/estimator_check.cpp src/feasibility_view.cpp
  PUBLIC_DEPS cbtrl::training
  PRIVATE_DEPS cbtrl::env_goal_reach_2d cbtrl::report)
add_library(cbtrl::training_goal_reach_2d ALIAS cbtrl_training_goal_reach_2d)
