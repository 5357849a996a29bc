# The coordinator of the paper's algorithm, its config, evaluation and run files.
find_package(yaml-cpp REQUIRED)
cbtrl_add_library(cbtrl_training
  SOURCES src/train_config.cpp src/evaluation.cpp src/run_files.cpp src/trainer.cpp src/run_setup.cpp src/figures.cpp src/method_comparison.cpp src/environments.cpp src/run_recorder.cpp src/run_progress.cpp src/violation_log.cpp src/best_policy.cpp src/stage_loop.cpp src/background_worker.cpp src/mask_foresight.cpp src/failure_escapes.cpp src/run_tables.cpp
  PUBLIC_DEPS cbtrl::actors cbtrl::learner cbtrl::feasibility cbtrl::btxml cbtrl::envs nlohmann_json::nlohmann_json
  PRIVATE_DEPS yaml-cpp cbtrl::io cbtrl::report)
add_library(cbtrl::training ALIAS cbtrl_training)

add_subdirectory(envs)
