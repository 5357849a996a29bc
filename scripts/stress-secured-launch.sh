#!/usr/bin/env bash
# The secured launch of the test suite (Security.ASecuredRun...), N times, two at a
# time on domains 201 and 202, each limited to 60 s: how many stall, and how many
# were rescued by a process joining again (docs/security.md, "Endpoints that never
# match"). Stalled runs keep their directories under OUT for their logs.
#   bash scripts/stress-secured-launch.sh [N=25] [OUT=runs/stress-secured]   (about 3 s a launch here)
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-25}
out=${2:-runs/stress-secured}
cli=${CBTRL_CLI:-./build/apps/cbtrl}
[[ -x $cli ]] || { cmake -S . -B build -G Ninja >/dev/null && cmake --build build; }
rm -rf "$out"
mkdir -p "$out"
bash scripts/make-certs.sh "$out/certs" 30 >/dev/null
loop() {  # DOMAIN
  for i in $(seq 1 "$n"); do
    local d="$out/d$1-$i" rc=0
    timeout 60 "$cli" launch tests/data/cbtrl_short.yaml --actors 2 --domain "$1" --security "$out/certs" --quiet \
      --set feasibility.pretrain_updates=50 --set feasibility.updates_per_collect=5 \
      --set 'stages[0].steps=4096' --set 'stages[1].steps=4096' --out "$d" >"$d.log" 2>&1 || rc=$?
    echo "$rc" >>"$out/codes.txt"
    grep -h "joining again" "$d"/logs/*.log >>"$out/rejoins.txt" 2>/dev/null || true
    if [[ $rc == 0 ]]; then rm -rf "$d" "$d.log"; fi
  done
}
: >"$out/codes.txt"
: >"$out/rejoins.txt"
loop 201 &
loop 202 &
wait
total=$(wc -l <"$out/codes.txt")
failed=$(grep -vc '^0$' "$out/codes.txt" || true)
echo "secured launches: $total, failed or stalled: $failed, rejoins that happened: $(wc -l <"$out/rejoins.txt")"
sort "$out/rejoins.txt" | sed 's/^/  /' | uniq -c
[[ $failed == 0 ]]
