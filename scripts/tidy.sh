#!/usr/bin/env bash
# clang-tidy-14 with .clang-tidy over every C++ source of the tree, against a
# configured build's compile_commands.json (default build/). Fails on any finding.
# About 10 min on two cores; not part of the suite.
#   bash scripts/tidy.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
tool=${CLANG_TIDY:-clang-tidy-14}
[[ -n ${CLANG_TIDY:-} ]] || bash scripts/install-deps.sh tidy
command -v "$tool" >/dev/null || { echo "tidy.sh: $tool not found" >&2; exit 2; }
[[ -f $build/compile_commands.json ]] || cmake -S . -B "$build" -G Ninja -DCBTRL_BUILD_BENCH=ON >/dev/null
out=$(mktemp)
trap 'rm -f "$out"' EXIT
status=0
git ls-files '*.cpp' | grep -v '^cmake/' | xargs -P "$(nproc)" -n 4 "$tool" -p "$build" --quiet --extra-arg=-Wno-unknown-warning-option > "$out" 2>/dev/null || status=$?
findings=$(grep -c ': \(warning\|error\): ' "$out" || true)
grep -A3 ': \(warning\|error\): ' "$out" || true
if [[ $status -ne 0 || $findings -ne 0 ]]; then
  echo "tidy.sh: $findings findings" >&2
  exit 1
fi
echo "tidy.sh: no findings"
