find_package(box2d REQUIRED)
cbtrl_add_library(cbtrl_env_goal_reach_2d
  SOURCES src/goal_reach_2d.cpp src/goal_reach_2d_feasibility.cpp
  PUBLIC_DEPS cbtrl::envs
  PRIVATE_DEPS box2d::box2d)
add_library(cbtrl::env_goal_reach_2d ALIAS cbtrl_env_goal_reach_2d)
