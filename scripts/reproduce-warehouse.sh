#!/usr/bin/env bash
# Reproduces docs/results/warehouse: BTRL and BT-Penalty (two at a time), then
# CBTRL, whose first estimator is trained on BTRL's saved dataset, and the
# "w. pc" evaluations of BTRL and BT-Penalty. Seed 1; about 35 minutes here (the 1000-episode evaluations are most of it).
# Usage: bash scripts/reproduce-warehouse.sh [OUT=runs/warehouse] [EPISODES=1000]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/warehouse}
episodes=${2:-1000}
cli=./build/apps/cbtrl
[[ -x $cli ]] || { cmake -S . -B build -G Ninja >/dev/null && cmake --build build --target cbtrl; }
mkdir -p "$out"/{btrl,bt_penalty,cbtrl}
train() {  # method [extra args]
  local method=$1; shift
  "$cli" train "configs/warehouse/$method.yaml" --seed 1 --out "$out/$method/seed1" --quiet "$@" > "$out/$method/seed1.log" 2>&1
}
train btrl &
train bt_penalty &
wait
# CBTRL's prior dataset is BTRL's saved transitions (configs/warehouse/cbtrl.yaml names runs/warehouse/...).
sed "s|prior_dataset: .*|prior_dataset: $out/btrl/seed1/feasibility/transitions.log|" configs/warehouse/cbtrl.yaml > "$out/cbtrl.yaml"
sed -i "s|^tree: trees/|tree: $PWD/trees/|" "$out/cbtrl.yaml"
"$cli" train "$out/cbtrl.yaml" --seed 1 --out "$out/cbtrl/seed1" --quiet > "$out/cbtrl/seed1.log" 2>&1 &
for m in btrl bt_penalty; do
  "$cli" eval "$out/$m/seed1" --episodes "$episodes" --with-pc >> "$out/$m/seed1.log" 2>&1   # eval_with_pc.json / .md
done
wait
"$cli" summarize "$out" > "$out/summary.md"
cat "$out/summary.md"
