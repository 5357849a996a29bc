#!/usr/bin/env bash
# Reproduces docs/results/goal_reach_2d: every method, 5 seeds, plus the "w. pc"
# evaluations of BTRL and BT-Penalty. Two runs at a time (2 cores).
# Usage: bash scripts/reproduce-goal-reach-2d.sh [OUT=runs/results]   (CBTRL_CLI=path/to/cbtrl)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/results}
cli=${CBTRL_CLI:-./build/apps/cbtrl}  # a copy, so that build/ can be rebuilt meanwhile
[[ -x $cli ]] || { cmake -S . -B build -G Ninja >/dev/null && cmake --build build --target cbtrl; }
jobs=()
for method in cbtrl btrl bt_penalty standard; do
  for seed in 1 2 3 4 5; do
    jobs+=("$method $seed")
  done
done
run_one() {
  local method=$1 seed=$2 dir="$out/$1/seed$2"
  "$cli" train "configs/goal_reach_2d/$method.yaml" --seed "$seed" --out "$dir" --quiet > "$dir.log" 2>&1
  if [[ $method == btrl || $method == bt_penalty ]]; then
    "$cli" eval "$dir" --with-pc >> "$dir.log" 2>&1   # eval_with_pc.json / .md
  fi
}
mkdir -p "$out"/{cbtrl,btrl,bt_penalty,standard}
for ((i = 0; i < ${#jobs[@]}; i += 2)); do
  run_one ${jobs[i]} &
  if (( i + 1 < ${#jobs[@]} )); then run_one ${jobs[i+1]} & fi
  wait
done
"$cli" summarize "$out" > "$out/summary.md"
cat "$out/summary.md"
