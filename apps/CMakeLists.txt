# The binaries. Only this layer picks concrete environments and transports.

add_library(cbtrl_commands STATIC cbtrl/analyze_command.cpp cbtrl/valuation_parser.cpp cbtrl/train_command.cpp
            cbtrl/env_commands.cpp cbtrl/summarize_command.cpp cbtrl/check_estimator_command.cpp cbtrl/view_command.cpp)
target_include_directories(cbtrl_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cbtrl_commands PUBLIC cbtrl::analysis cbtrl::btxml cbtrl::training cbtrl::view nlohmann_json::nlohmann_json
                      PRIVATE cbtrl::io cbtrl::options)

if(CBTRL_BUILD_TRANSPORT)  # `cbtrl launch` needs the distributed processes
  target_sources(cbtrl_commands PRIVATE cbtrl/launch_command.cpp)
  target_link_libraries(cbtrl_commands PUBLIC cbtrl::distributed)
  target_compile_definitions(cbtrl_commands PUBLIC CBTRL_WITH_DISTRIBUTED=1)
  set(cbtrl_process_binaries cbtrl-actor cbtrl-learner cbtrl-feasibility)
endif()

add_executable(cbtrl cbtrl/main.cpp)
target_link_libraries(cbtrl PRIVATE cbtrl_commands cbtrl::environments CLI11::CLI11 cbtrl::options)
if(CBTRL_BUILD_TRANSPORT)
  add_dependencies(cbtrl ${cbtrl_process_binaries})  # `cbtrl launch` runs them
endif()
