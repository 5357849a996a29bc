# Environments. Each one is a target of its own; `cbtrl::envs` is the interface,
# training::environment(name) builds any of them (training/envs registers them).
add_library(cbtrl_envs INTERFACE)
target_include_directories(cbtrl_envs INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common/include)
target_link_libraries(cbtrl_envs INTERFACE cbtrl::bt)
add_library(cbtrl::envs ALIAS cbtrl_envs)

add_subdirectory(goal_reach_2d)
add_subdirectory(warehouse)
