cbtrl_add_library(cbtrl_env_registry
  SOURCES src/registry.cpp
  PUBLIC_DEPS cbtrl::envs
  PRIVATE_DEPS cbtrl::env_goal_reach_2d cbtrl::env_warehouse)
add_library(cbtrl::env_registry ALIAS cbtrl_env_registry)
