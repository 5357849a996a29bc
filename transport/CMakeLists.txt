# The one place that sees Fast DDS: participants, topics and typed endpoints for
# the learning messages. Public headers carry no Fast DDS types.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
cbtrl_add_library(cbtrl_transport
  SOURCES src/transition_check.cpp src/dds_transport.cpp src/network_settings.cpp
  PUBLIC_DEPS cbtrl::rl cbtrl::nn
  PRIVATE_DEPS cbtrl::idl)
add_library(cbtrl::transport ALIAS cbtrl_transport)
