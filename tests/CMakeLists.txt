find_package(GTest REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # the live view's tests are HTTP clients
include(GoogleTest)

# cbtrl_add_test(NAME SOURCES... DEPS...): one GoogleTest binary per topic.
function(cbtrl_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest_main cbtrl::options)
  target_compile_definitions(${name} PRIVATE CBTRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             CBTRL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

cbtrl_add_test(test_bt SOURCES bt/test_expression.cpp bt/test_tick.cpp bt/test_condition_binding.cpp DEPS cbtrl::bt)
cbtrl_add_test(test_btxml SOURCES bt/test_xml_loader.cpp DEPS cbtrl::btxml)
cbtrl_add_test(test_analysis
  SOURCES analysis/test_boolean_function.cpp analysis/test_convergence.cpp analysis/test_paper_trees.cpp
          analysis/test_random_trees.cpp
  DEPS cbtrl::analysis cbtrl::btxml)
cbtrl_add_test(test_cli SOURCES apps/test_cli_analyze.cpp DEPS nlohmann_json::nlohmann_json)
add_dependencies(test_cli cbtrl)
target_compile_definitions(test_cli PRIVATE CBTRL_CLI="$<TARGET_FILE:cbtrl>")

cbtrl_add_test(test_nn SOURCES nn/test_mlp.cpp nn/test_snapshot.cpp DEPS cbtrl::nn)
# Not through cbtrl_add_test: without cbtrl::options, as a program outside the project.
add_executable(test_abi nn/test_abi.cpp)
target_link_libraries(test_abi PRIVATE cbtrl::nn GTest::gtest_main)
gtest_discover_tests(test_abi DISCOVERY_TIMEOUT 60)
cbtrl_add_test(test_rl
  SOURCES rl/test_masked_categorical.cpp rl/test_transition_batch.cpp rl/test_policy_head.cpp rl/test_ppo.cpp rl/test_dqn.cpp rl/test_feasibility.cpp rl/test_exploration.cpp
  DEPS cbtrl::rl)
cbtrl_add_test(test_envs SOURCES envs/test_goal_reach_2d.cpp envs/test_goal_reach_2d_feasibility.cpp envs/test_warehouse.cpp
  DEPS cbtrl::env_goal_reach_2d cbtrl::env_warehouse)
cbtrl_add_test(test_training
  SOURCES training/test_train_config.cpp training/test_actor_loop.cpp training/test_violation_log.cpp training/test_best_policy.cpp training/test_estimator_check.cpp training/test_background_worker.cpp training/test_run_files.cpp training/test_run_progress.cpp training/test_stage_loop.cpp training/test_algorithms.cpp training/test_mask_foresight.cpp training/test_failure_escapes.cpp
          training/test_environments.cpp training/test_new_algorithm.cpp support/registered_environments.cpp
  DEPS cbtrl::training cbtrl::environments cbtrl::training_goal_reach_2d cbtrl::env_goal_reach_2d cbtrl::env_warehouse)
cbtrl_add_test(test_cli_training SOURCES apps/test_cli_training.cpp DEPS nlohmann_json::nlohmann_json)
add_dependencies(test_cli_training cbtrl)
target_compile_definitions(test_cli_training PRIVATE CBTRL_CLI="$<TARGET_FILE:cbtrl>")
cbtrl_add_test(test_report SOURCES report/test_canvas.cpp report/test_tensorboard.cpp DEPS cbtrl::report)
if(CBTRL_BUILD_TRANSPORT)
  cbtrl_add_test(test_transport SOURCES transport/test_dds_loopback.cpp DEPS cbtrl::transport)
endif()
cbtrl_add_test(test_feasibility SOURCES feasibility/test_transition_log.cpp feasibility/test_feasibility_trainer.cpp
  DEPS cbtrl::feasibility cbtrl::btxml)
if(CBTRL_BUILD_TRANSPORT)
  cbtrl_add_test(test_distributed SOURCES distributed/test_launch.cpp distributed/test_delivery_ledger.cpp distributed/test_batch_gate.cpp distributed/test_message_checks.cpp distributed/test_security.cpp distributed/test_live_view.cpp distributed/test_live_status.cpp distributed/test_progress_line.cpp distributed/test_multi_host.cpp
          support/registered_environments.cpp
    DEPS cbtrl::distributed cbtrl::environments PkgConfig::CPP_HTTPLIB)
  add_dependencies(test_distributed cbtrl)
  target_compile_definitions(test_distributed PRIVATE CBTRL_CLI="$<TARGET_FILE:cbtrl>")
endif()
find_package(yaml-cpp REQUIRED)
# The live view and the deploy manifests: one binary (each link under ASan costs the suite time).
cbtrl_add_test(test_view SOURCES view/test_run_view.cpp view/test_page_in_chromium.cpp deploy/test_manifests.cpp
                          support/registered_environments.cpp
  DEPS cbtrl::view cbtrl::training cbtrl::environments PkgConfig::CPP_HTTPLIB yaml-cpp)
cbtrl_add_test(test_io SOURCES io/test_bounded_file.cpp DEPS cbtrl::io)
