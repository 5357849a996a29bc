find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)  # single precision (Debian's default build)
cbtrl_add_library(cbtrl_env_warehouse
  SOURCES src/warehouse_layout.cpp src/forklift.cpp src/warehouse.cpp src/distance_field.cpp
  PUBLIC_DEPS cbtrl::envs
  PRIVATE_DEPS PkgConfig::BULLET)
add_library(cbtrl::env_warehouse ALIAS cbtrl_env_warehouse)
