#!/usr/bin/env bash
# ThreadSanitizer over the tests whose code runs threads in one process: the
# feasibility ensemble's members (one thread each, in lockstep), the single-process
# trainer's background worker, and `cbtrl train`, which uses both. The DDS
# processes are single-threaded loops over Fast DDS's own threads, which are not
# instrumented, so transport/ is left out (-DCBTRL_BUILD_TRANSPORT=OFF).
#   bash scripts/tsan.sh [BUILD_DIR=build-tsan]    (about 6 min from scratch here; 2026-12-22: 30 tests, no report)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-tsan}
cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCBTRL_BUILD_TRANSPORT=OFF -DCBTRL_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="-fsanitize=thread" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" >/dev/null
cmake --build "$dir" --target test_rl test_feasibility test_training test_cli_training cbtrl
TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1" OPENBLAS_NUM_THREADS=1 \
  ctest --test-dir "$dir" --output-on-failure --timeout 900 \
  -R '^(FeasibilityEstimator|FeasibilityTrainer|BackgroundWorker|CliTraining|StageLoop)\.'
