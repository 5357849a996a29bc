#!/usr/bin/env bash
# Installs dependencies, builds, and runs the whole test suite twice: a Release
# build, then an ASan+UBSan build of the same tests. This is what .ci/run calls.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
bash scripts/format.sh --check  # the tree as .clang-format has it

jobs=$(nproc)
run_suite() {
  local dir=$1; shift
  cmake -S . -B "$dir" -G Ninja -DCBTRL_BUILD_BENCH=ON -DCBTRL_WERROR=ON "$@" >/dev/null  # a warning fails CI
  cmake --build "$dir" -j "$jobs"
  ctest --test-dir "$dir" --output-on-failure -j "$jobs" --timeout 600
}

echo "== Release build and tests"
run_suite build -DCMAKE_BUILD_TYPE=Release

if [[ "${CBTRL_SKIP_SANITIZERS:-0}" != 1 ]]; then
  echo "== AddressSanitizer + UndefinedBehaviorSanitizer build and tests"
  # -O1 -g1 (line tables): what ASan recommends, and 5.2 min to build here
  # against 7.7 min at RelWithDebInfo's -O2 -g, for about 20 s more test time.
  # The sanitizer options and one OpenBLAS thread are built into every executable
  # of this build (cmake/sanitizer_defaults.cpp), so a bare ctest there runs alike.
  run_suite build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" \
      -DCBTRL_SANITIZE=ON -DCBTRL_BUILD_BENCH=OFF \
      -DCBTRL_ARCH=portable  # a second ISA, and no false warnings from gcc 12's AVX-512 headers under ASan
fi
