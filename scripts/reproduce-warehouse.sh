#!/usr/bin/env bash
# Reproduces docs/results/warehouse: the paper's Table I on the warehouse. For
# each seed: BTRL, BT-Penalty and CBTRL, whose first estimator is pretrained on
# that seed's BTRL dataset (its prior, as in the paper), and the "w. pc"
# evaluations of BTRL and BT-Penalty (cbtrl eval --with-pc); one job a core
# (JOBS, default nproc), each started as soon as what it needs is done.
# Then the table over seeds (summary.md, cbtrl summarize) and the training figure
# of every stage for the three methods (figures/). Each final evaluation runs
# EPISODES episodes of the evaluation layout (task_eval).
#
# Usage: bash scripts/reproduce-warehouse.sh [OUT=runs/warehouse]
#   SEEDS="1 2 3" EPISODES=1000 JOBS=$(nproc) (environment variables); CBTRL_CLI=path runs that
#   cbtrl binary instead of building ./build/apps/cbtrl (a copy leaves build/ free)
# The BTRL datasets (feasibility/transitions.log, about 6.5 GB a seed) stay in OUT.
# One CBTRL trains at a time: with its prior in memory one peaks at 15.9 GB.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/warehouse}
seeds=${SEEDS:-1 2 3}
episodes=${EPISODES:-1000}
cli=${CBTRL_CLI:-./build/apps/cbtrl}
if [[ -z ${CBTRL_CLI:-} ]]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build build --target cbtrl >/dev/null
fi
mkdir -p "$out"/{btrl,bt_penalty,cbtrl}
start=$(date +%s)
stamp() { echo "[$(( $(date +%s) - start )) s] $*"; }

# The jobs, in the order they are started when a core is free and what they need
# is done: every seed's BTRL first (each CBTRL needs its seed's BTRL dataset),
# then the CBTRLs (one at a time), then BT-Penalty and the "w. pc" evaluations. On
# two cores this keeps both busy (the stages of one run are sequential): a CBTRL
# trains beside the next seed's BTRL or a BT-Penalty instead of beside two short
# evaluations.
declare -a order=()
declare -A needs=() task=() pid_of=() finished=()
job() {  # name "needs..." command...
  local name=$1 need=$2
  shift 2
  order+=("$name")
  needs[$name]=$need
  task[$name]=$(printf '%q ' "$@")
}
train() {  # method seed config
  local method=$1 seed=$2 config=$3
  rm -rf "$out/$method/seed$seed"
  "$cli" train "$config" --seed "$seed" --out "$out/$method/seed$seed" --quiet > "$out/$method/seed$seed.log" 2>&1 ||
    { echo "training $method seed $seed failed: $out/$method/seed$seed.log" >&2; tail -5 "$out/$method/seed$seed.log" >&2; exit 1; }
}
train_cbtrl() {  # seed: its prior dataset is this seed's BTRL log; the tree path stays relative to the repository
  local seed=$1
  sed "s|^\( *\)prior_dataset: .*|\1prior_dataset: $out/btrl/seed$seed/feasibility/transitions.log|" configs/warehouse/cbtrl.yaml \
    > "$out/cbtrl/seed$seed.yaml"
  train cbtrl "$seed" "$out/cbtrl/seed$seed.yaml"
}
eval_with_pc() {  # method seed
  "$cli" eval "$out/$1/seed$2" --episodes "$episodes" --with-pc >> "$out/$1/seed$2.log" 2>&1 ||
    { echo "evaluating $1 seed $2 failed: $out/$1/seed$2.log" >&2; exit 1; }
}
for seed in $seeds; do job "btrl$seed" "" train btrl "$seed" configs/warehouse/btrl.yaml; done
# One CBTRL at a time: with its 17.5M-transition prior one peaks at 15.9 GB,
# and two on this 24 GB machine were killed for memory (2026-12-25).
prev=
for seed in $seeds; do
  job "cbtrl$seed" "btrl$seed${prev:+ cbtrl$prev}" train_cbtrl "$seed"
  prev=$seed
done
for seed in $seeds; do job "bt_penalty$seed" "" train bt_penalty "$seed" configs/warehouse/bt_penalty.yaml; done
for seed in $seeds; do
  job "btrl$seed-pc" "btrl$seed" eval_with_pc btrl "$seed"
  job "bt_penalty$seed-pc" "bt_penalty$seed" eval_with_pc bt_penalty "$seed"
done

ready() {  # name: every job it needs has finished
  local n
  for n in ${needs[$1]}; do [[ -n ${finished[$n]:-} ]] || return 1; done
}

cores=${JOBS:-$(nproc)}
running=0
trap 'kill $(jobs -p) 2>/dev/null' EXIT
while ((${#finished[@]} < ${#order[@]})); do
  for name in "${order[@]}"; do
    ((running < cores)) || break
    [[ -n ${pid_of[$name]:-} ]] && continue
    ready "$name" || continue
    stamp "start $name"
    eval "${task[$name]}" &
    pid_of[$name]=$!
    running=$((running + 1))
  done
  ((running > 0)) || { echo "no job can start: a job needs one that is not in the list" >&2; exit 1; }
  done_pid=
  status=0
  wait -n -p done_pid || status=$?
  for name in "${order[@]}"; do
    [[ ${pid_of[$name]:-} == "$done_pid" ]] || continue
    ((status == 0)) || { echo "$name failed (exit $status); stopping the others" >&2; exit 1; }
    finished[$name]=1
    running=$((running - 1))
    stamp "done $name"
  done
done
trap - EXIT
stamp "table and figures"
"$cli" summarize "$out" --figures "$out/figures" > "$out/summary.md"
cat "$out/summary.md"
# What docs/results/warehouse holds: the table and figures; eval*.json,
# eval_episodes.csv and train_summary.json of every run; each CBTRL run's config and checkpoints (no
# datasets), so that `cbtrl eval DIR` re-evaluates it; paths relative to the
# repository, never this machine's.
results="$out/results"
rm -rf "$results"
mkdir -p "$results"
cp -r "$out/summary.md" "$out/figures" "$results/"
repo="$PWD/"
for run in "$out"/*/seed*/; do
  rel=${run#"$out/"}
  mkdir -p "$results/$rel"
  # eval*_episodes.csv: summarize's table of where the episodes began.
  for f in eval.json eval_with_pc.json train_summary.json eval.md eval_with_pc.md eval_episodes.csv eval_with_pc_episodes.csv; do
    [[ -f "$run/$f" ]] && sed "s|$repo||g" "$run/$f" > "$results/$rel/$f"
  done
  if [[ $rel == cbtrl/* ]]; then
    sed "s|$repo||g" "$run/config.yaml" > "$results/$rel/config.yaml"
    cp -r "$run/checkpoints" "$results/$rel/"
    mkdir -p "$results/$rel/plots" && cp "$run/plots/trajectories.png" "$results/$rel/plots/"
  fi
done
stamp "done: $results is what docs/results/warehouse holds"
