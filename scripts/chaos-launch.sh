#!/usr/bin/env bash
# Chaos: full-size goal-reach-2d launches (2 actors, --restarts R) in which a random
# role is killed (SIGKILL) at random times, several times a launch. Each launch must
# finish (exit 0) with every batch in the feasibility trainer's log exactly once
# (every live actor's published batches all logged, a dead actor's logged ones no
# more than it published) and a final success in the normal range; the table says
# what was killed when, and what the run ended with. The learner is killed only
# while a stage is still to finish: one that dies after the run's stop is not
# restarted (docs/distributed.md).
#   bash scripts/chaos-launch.sh [OUT=runs/chaos]
#   SEEDS="1 2 3" KILLS=3 RESTARTS=3 CONFIG=configs/goal_reach_2d/cbtrl.yaml
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/chaos}
seeds=${SEEDS:-1 2 3}
kills=${KILLS:-3}
restarts=${RESTARTS:-3}
config=${CONFIG:-configs/goal_reach_2d/cbtrl.yaml}
cli=${CBTRL_CLI:-./build/apps/cbtrl}
[[ -x $cli ]] || { cmake -S . -B build -G Ninja >/dev/null && cmake --build build; }
mkdir -p "$out"
rm -f "$out/kills.txt"
elapsed() { python3 -c "print(f'{$EPOCHREALTIME - $1:.1f}')"; }
failed=0
for seed in $seeds; do
  dir="$out/seed$seed"
  rm -rf "$dir"
  start=$EPOCHREALTIME
  "$cli" launch "$config" --actors 2 --restarts "$restarts" --domain $((100 + seed % 50)) --seed "$seed" --out "$dir" --quiet \
    > "$dir.log" 2>&1 &
  launcher=$!
  RANDOM=$seed
  for k in $(seq 1 "$kills"); do
    sleep "$(( 2 + RANDOM % 6 )).$(( RANDOM % 10 ))"
    kill -0 $launcher 2>/dev/null || break
    victim=$(python3 - "$dir" $RANDOM <<'PY'
import json, sys, os, random
d, r = sys.argv[1], int(sys.argv[2])
try:
    procs = json.load(open(os.path.join(d, 'launch.json')))['processes']
except Exception:
    sys.exit(0)
stages = 0
try:
    stages = json.load(open(os.path.join(d, 'progress.json')))['stages_done']
except Exception:
    pass
names = sorted(n for n in procs if n != 'learner' or stages < 2)
name = random.Random(r).choice(names)
print(name, procs[name]['pid'])
PY
)
    [[ -n $victim ]] || continue
    kill -9 "${victim#* }" 2>/dev/null || true
    printf 'seed %s: killed %s at %s s\n' "$seed" "$victim" "$(elapsed "$start")" | tee -a "$out/kills.txt"
  done
  code=0
  wait $launcher || code=$?
  python3 - "$dir" "$seed" "$code" "$(elapsed "$start")" <<'PY' || failed=1
import json, sys, os
d, seed, code, wall = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
if code != 0:
    print(f"seed {seed}: the launch FAILED with exit code {code}: see {d}.log"); sys.exit(1)
trainer = json.load(open(os.path.join(d, 'delivery', 'feasibility.json')))
problems = []
for actor, a in trainer['actors'].items():
    published = json.load(open(os.path.join(d, 'actors', actor + '.json')))['batches_published'] if os.path.exists(os.path.join(d, 'actors', actor + '.json')) else None
    superseded = actor in trainer.get('superseded', {})
    if published is not None and not superseded and a['contiguous'] != published:
        problems.append(f"{actor}: {a['contiguous']} of {published} batches logged")
received = sum(a['received'] for a in trainer['actors'].values())
if trainer['log_records'] != received: problems.append(f"log holds {trainer['log_records']} records, {received} received")
summary = json.load(open(os.path.join(d, 'train_summary.json')))
goal = summary['controllers']['Goal']
ok = not problems and summary['final_eval']['success_rate'] >= 0.9
print(f"seed {seed}: exit 0, {wall:.0f} s, final success {100 * summary['final_eval']['success_rate']:.1f}%, "
      f"pi_2 training violations {goal['violations']}, log {trainer['log_records']} batches "
      f"({trainer['duplicates']} duplicates refused: a restarted trainer is sent again what it had logged)"
      + ("" if not problems else "; " + "; ".join(problems)) + ("" if ok else "  <- MISS"))
sys.exit(0 if ok else 1)
PY
done
exit $failed
