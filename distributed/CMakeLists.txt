# The processes of the distributed system and the local launcher, on top of
# training/ and transport/ (the only DDS code). The process binaries' mains are in
# actors/process, learner/process and feasibility/process.
cbtrl_add_library(cbtrl_distributed
  SOURCES src/process.cpp src/delivery_ledger.cpp src/rejections.cpp src/batch_gate.cpp src/message_checks.cpp src/network_exchange.cpp src/run_end.cpp src/actor_process.cpp
          src/learner_process.cpp src/feasibility_process.cpp src/launcher.cpp src/live_status.cpp src/progress_line.cpp src/trainer_restart_state.cpp
  PUBLIC_DEPS cbtrl::training cbtrl::transport nlohmann_json::nlohmann_json
  PRIVATE_DEPS CLI11::CLI11 cbtrl::io)
add_library(cbtrl::distributed ALIAS cbtrl_distributed)

# Next to the cbtrl binary (build/apps), where `cbtrl launch` looks for them.
foreach(role actor learner feasibility)
  set(dir ${role})
  if(role STREQUAL "actor")
    set(dir actors)
  endif()
  add_executable(cbtrl-${role} ${PROJECT_SOURCE_DIR}/${dir}/process/main.cpp)
  target_link_libraries(cbtrl-${role} PRIVATE cbtrl::distributed cbtrl::environments cbtrl::options)
  set_target_properties(cbtrl-${role} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/apps)
endforeach()
