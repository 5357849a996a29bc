#!/usr/bin/env bash
# Long fuzzing runs with libFuzzer (Clang, AddressSanitizer + UndefinedBehaviorSanitizer)
# of every reader of untrusted bytes: the BT XML loader, the condition-expression
# parser, the YAML config reader, parameter snapshots, the transition log and the
# network's TransitionBatch samples (fuzz/). The suite runs a short form of each
# (ctest -R '^Fuzz\.': seeds and seeded mutations, no libFuzzer).
# Usage: bash scripts/fuzz.sh [RUNS=1000000] [TARGET...]
#   FUZZ_OUT=runs/fuzz: corpora (kept and grown across runs), findings and logs,
#   and the table FUZZ_OUT.md. A finding is a file in FUZZ_OUT/<target>/findings/
#   (emptied when the target runs again); replay it with build-fuzz/fuzz/<target> FILE.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-1000000}
shift || true
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(fuzz_tree_xml fuzz_expression fuzz_train_config fuzz_snapshot fuzz_transition_log fuzz_transition_sample)
out=${FUZZ_OUT:-runs/fuzz}
build=build-fuzz

bash scripts/install-deps.sh fuzz
CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" \
  -DCBTRL_FUZZ_ENGINE=libfuzzer -DCBTRL_SANITIZE=ON -DCBTRL_BUILD_TESTS=OFF -DCBTRL_BUILD_BENCH=OFF -DCBTRL_ARCH=portable >/dev/null
cmake --build "$build" --target make_fuzz_seeds "${targets[@]}"
# Binary seeds come from the formats' encoders; text seeds from the repository.
"$build/fuzz/make_fuzz_seeds" "$build/fuzz/seeds" >/dev/null

seeds_of() {
  case $1 in
    fuzz_tree_xml) echo trees fuzz/corpus/tree_xml ;;
    fuzz_expression) echo fuzz/corpus/expression ;;
    fuzz_train_config) echo configs tests/data ;;
    fuzz_snapshot) echo "$build/fuzz/seeds/snapshot" ;;
    fuzz_transition_log) echo "$build/fuzz/seeds/transition_log" ;;
    fuzz_transition_sample) echo "$build/fuzz/seeds/transition_sample" ;;
  esac
}

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:new_delete_type_mismatch=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
mkdir -p "$out"
printf '| target | executions | seconds | exec/s | corpus | findings |\n|---|---|---|---|---|---|\n' > "$out.md.tmp"
for t in "${targets[@]}"; do
  corpus="$out/$t/corpus"
  rm -rf "$out/$t/findings"  # this run's findings only (the corpus is kept)
  mkdir -p "$corpus" "$out/$t/findings"
  start=$(date +%s)
  # The corpus directory grows across runs; the seeds are read, never written.
  if "$build/fuzz/$t" -runs="$runs" -max_len=65536 -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
       -artifact_prefix="$out/$t/findings/" "$corpus" $(seeds_of "$t") > "$out/$t/log.txt" 2>&1; then
    found=0
  else
    found=$(ls "$out/$t/findings" | wc -l); status=1
  fi
  secs=$(( $(date +%s) - start ))
  # (printed twice when a finding stops the run)
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$out/$t/log.txt" | tail -1 | grep -o '[0-9]*$' || echo 0)
  rate=$(( execs / (secs > 0 ? secs : 1) ))
  printf '| %s | %s | %s | %s | %s | %s |\n' "$t" "$execs" "$secs" "$rate" "$(ls "$corpus" | wc -l)" "$found" | tee -a "$out.md.tmp"
done
mv "$out.md.tmp" "$out.md"
echo "table: $out.md; logs and findings: $out/<target>/"
exit $status
