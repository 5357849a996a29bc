#!/usr/bin/env bash
# A containerised cluster run on this machine, without a registry (docs/deploy.md):
# builds a Debian 12 base image from Debian's packages (debootstrap) and the cbtrl
# image (deploy/container/Containerfile), then plays the Kubernetes manifests of
# deploy/k8s with podman (a Discovery Server, the learner, the feasibility trainer
# and ACTORS actors, each pod in its own network namespace on an internal podman
# network, talking UDP through the Discovery Server only), with a small overlay:
# the local image, the server's fixed address, the actor count. Checks that the run
# finishes, that its eval.json meets a local launch's bar (>= 95% success), that
# the trainer logged every actor's batches exactly once, and that `kube down`
# leaves nothing running. Prints its figures. Not part of the default suite.
#   bash scripts/test-cluster.sh [ACTORS]     (default 3; about 15 min the first time, the image build most of it)
set -euo pipefail
cd "$(dirname "$0")/.."
actors="${1:-3}"
[[ "$actors" =~ ^[1-9][0-9]?$ ]] || { echo "test-cluster: ACTORS must be 1..99, not '$actors'" >&2; exit 2; }

bash scripts/install-deps.sh cluster
export CONTAINERS_CONF="$PWD/deploy/container/containers.conf"
work="$PWD/runs/cluster-test"
net=cbtrl-test
subnet_prefix=10.89.231
server_ip="$subnet_prefix.10"
image=localhost/cbtrl:dev
started=$(date +%s)
say() { echo "test-cluster: $*"; }

cleanup() {
  for f in actors feasibility learner discovery; do
    [[ -f "$work/k8s/$f.yaml" ]] && podman kube down "$work/k8s/$f.yaml" >/dev/null 2>&1 || true
  done
  podman network rm -f "$net" >/dev/null 2>&1 || true
}
trap cleanup EXIT
cleanup
rm -rf "$work"
mkdir -p "$work/k8s"

# 1. The base image: Debian 12 from the mirror apt uses (no registry here).
if ! podman image exists localhost/debian:12; then
  mirror=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
  [[ -n "$mirror" ]] || mirror=$(awk '$1 == "deb" {print $2; exit}' /etc/apt/sources.list)
  say "debootstrap bookworm from $mirror"
  rootfs=$(mktemp -d)
  debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"$work/debootstrap.log" 2>&1
  tar -C "$rootfs" -c . | podman import --change "ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin" - localhost/debian:12 >/dev/null
  rm -rf "$rootfs"
fi
base_done=$(date +%s)

# 2. The cbtrl image, as a cluster would build it.
say "building $image (log: $work/build.log)"
podman build -f deploy/container/Containerfile --build-arg BASE=localhost/debian:12 -t "$image" . >"$work/build.log" 2>&1 \
  || { tail -30 "$work/build.log"; exit 1; }
image_done=$(date +%s)
image_bytes=$(podman image inspect "$image" --format '{{.Size}}')

# Bad input to the image: an unknown role exits 64, a run directory it cannot write 73, each named.
set +e
podman run --rm --network none "$image" no-such-role >"$work/bad-role.log" 2>&1; bad_role=$?
podman run --rm --network none --read-only "$image" learner --config /opt/cbtrl/configs/goal_reach_2d/cbtrl.yaml \
  --run-dir /opt/cbtrl/run >"$work/bad-volume.log" 2>&1; bad_volume=$?
set -e
[[ $bad_role == 64 ]] && grep -q "unknown role 'no-such-role'" "$work/bad-role.log" \
  || { say "FAILED: an unknown role gave $bad_role: $(cat "$work/bad-role.log")"; exit 1; }
[[ $bad_volume == 73 ]] && grep -q "/opt/cbtrl/run is not writable" "$work/bad-volume.log" \
  || { say "FAILED: an unwritable run directory gave $bad_volume: $(cat "$work/bad-volume.log")"; exit 1; }

# 3. The manifests of deploy/k8s with the overlay, on an internal network.
podman network create --internal --subnet "$subnet_prefix.0/24" "$net" >/dev/null
run_id="cluster-test-$(date +%s)"
for f in config discovery learner feasibility actors; do
  sed -e "s#image: cbtrl:latest#image: $image#" \
      -e "s#discovery-server: cbtrl-discovery:11811#discovery-server: $server_ip:11811#" \
      -e "s#^  run-id: .*#  run-id: $run_id#" \
      -e "s#^  actors: \".*\"#  actors: \"$actors\"#" \
      -e "s#^  replicas: 3#  replicas: $actors#" \
      "deploy/k8s/$f.yaml" >"$work/k8s/$f.yaml"
done
play() { podman kube play --network "$net" --configmap "$work/k8s/config.yaml" "$@" >>"$work/play.log" 2>&1 || { cat "$work/play.log"; exit 1; }; }
play --ip "$server_ip" "$work/k8s/discovery.yaml"
play "$work/k8s/learner.yaml"
play "$work/k8s/feasibility.yaml"
play "$work/k8s/actors.yaml"
say "playing: Discovery Server at $server_ip, learner, feasibility trainer, $actors actors on network $net"

# 4. The run ends when the learner's container does.
code=$(timeout 1800 podman wait cbtrl-learner-learner) || code=timeout
trainer_code=$(timeout 120 podman wait cbtrl-feasibility-feasibility) || trainer_code=timeout
run_done=$(date +%s)
for c in cbtrl-learner-learner cbtrl-feasibility-feasibility; do podman logs "$c" >"$work/$c.log" 2>&1 || true; done
[[ "$code" == 0 ]] || { say "the learner ended with $code"; tail -20 "$work/cbtrl-learner-learner.log"; exit 1; }
[[ "$trainer_code" == 0 ]] || { say "the feasibility trainer ended with $trainer_code"; tail -20 "$work/cbtrl-feasibility-feasibility.log"; exit 1; }
learner_dir=$(podman volume inspect cbtrl-learner-runs --format '{{.Mountpoint}}')/run
trainer_dir=$(podman volume inspect cbtrl-feasibility-runs --format '{{.Mountpoint}}')/run
cp -r "$learner_dir" "$work/learner-run"
cp -r "$trainer_dir" "$work/feasibility-run"

# 5. What the run shows.
python3 - "$work" "$actors" <<'EOF'
import json, sys
work, actors = sys.argv[1], int(sys.argv[2])
ev = json.load(open(f"{work}/learner-run/eval.json"))
summary = json.load(open(f"{work}/learner-run/train_summary.json"))
trainer = json.load(open(f"{work}/feasibility-run/delivery/feasibility.json"))
learner = json.load(open(f"{work}/learner-run/delivery/learner.json"))
problems = []
if ev["success_rate"] < 0.95:
    problems.append(f"success {ev['success_rate']:.3f} < 0.95 over {ev['episodes']} episodes")
for who, d in (("trainer", trainer), ("learner", learner)):
    if not d["complete"]:
        problems.append(f"the {who}'s delivery is not complete: {json.dumps(d)[:400]}")
    if len(d["actors"]) != actors:
        problems.append(f"the {who} heard from {len(d['actors'])} actors, not {actors}")
    for a, v in d["actors"].items():
        if v["duplicates"] != 0 or v["contiguous"] != v["received"]:
            problems.append(f"{who} <- {a}: {v}")
received = sum(v["received"] for v in trainer["actors"].values())
if trainer["log_records"] != received:
    problems.append(f"the trainer logged {trainer['log_records']} records of {received} batches")
print(f"test-cluster: success {100 * ev['success_rate']:.1f}% over {ev['episodes']} episodes; "
      f"training wall {summary['wall_seconds']:.0f} s; {received} batches from {len(trainer['actors'])} actors, "
      f"each logged once: {trainer['log_records'] == received}")
for p in problems:
    print("test-cluster: FAILED:", p)
sys.exit(1 if problems else 0)
EOF

# 6. kube down leaves nothing running.
for f in actors feasibility learner discovery; do podman kube down "$work/k8s/$f.yaml" >/dev/null 2>&1 || true; done
sleep 2
running=$(podman ps --format '{{.Names}}' | grep -E '^cbtrl-' || true)
[[ -z "$running" ]] || { say "FAILED: still running after kube down: $running"; exit 1; }
# podman 4.3 can leave an emptied pod of a restarting Deployment behind; it runs nothing.
left=$(podman pod ps --format '{{.Name}}' | grep -E '^cbtrl-' || true)
[[ -z "$left" ]] || { say "removing emptied pods kube down left: $left"; podman pod rm -f $left >/dev/null; }
podman volume rm -f cbtrl-learner-runs cbtrl-feasibility-runs >/dev/null 2>&1 || true
ended=$(date +%s)
say "passed: base image $((base_done - started)) s, cbtrl image $((image_done - base_done)) s ($((image_bytes / 1000000)) MB), run $((run_done - image_done)) s, total $((ended - started)) s"
