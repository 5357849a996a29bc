#!/bin/sh
# The image's one entrypoint: the first argument is the role, the rest its flags.
#   learner | feasibility | actor ARGS   cbtrl-<role> ARGS (each role's --help)
#   discovery-server                     fast-discovery-server on CBTRL_SERVER_LISTEN:CBTRL_SERVER_PORT
#   cbtrl ARGS                           the CLI (analyze, eval, summarize, view, ...)
# Actors: CBTRL_ACTOR_FROM_HOSTNAME=1 names the actor after its host (a pod of a
# Deployment) and the time it started, and derives its index, which seeds its
# environments, from that name. A container restarted in its pod is then a new
# actor: under its old name its batches would start again at sequence number 0
# and be refused as duplicates (docs/deploy.md).
set -eu
role="${1:---help}"
[ "$#" -gt 0 ] && shift

# A run directory that cannot be written is named before the process starts.
check_run_dir() {
  dir=""
  prev=""
  for a in "$@"; do
    [ "$prev" = "--run-dir" ] && dir="$a"
    prev="$a"
  done
  [ -n "$dir" ] || return 0
  if ! mkdir -p "$dir" 2>/dev/null || [ ! -w "$dir" ]; then
    echo "cbtrl image: the run directory $dir is not writable by uid $(id -u) (mount a volume there that this user may write)" >&2
    exit 73
  fi
}

case "$role" in
  learner|feasibility)
    check_run_dir "$@"
    exec "/opt/cbtrl/bin/cbtrl-$role" "$@" ;;
  actor)
    check_run_dir "$@"
    if [ "${CBTRL_ACTOR_FROM_HOSTNAME:-0}" = 1 ]; then
      name="$(hostname)-$(date +%s)"
      index=$(( $(printf '%s' "$name" | cksum | cut -d' ' -f1) % 1000000 ))
      exec /opt/cbtrl/bin/cbtrl-actor "$@" --id "$name" --index "$index"
    fi
    exec /opt/cbtrl/bin/cbtrl-actor "$@" ;;
  discovery-server)
    exec fast-discovery-server -i "${CBTRL_SERVER_ID:-0}" -l "${CBTRL_SERVER_LISTEN:-0.0.0.0}" -p "${CBTRL_SERVER_PORT:-11811}" "$@" ;;
  cbtrl)
    exec /opt/cbtrl/bin/cbtrl "$@" ;;
  -h|--help)
    echo "usage: ROLE [ARGS]; ROLE is learner, feasibility, actor, discovery-server or cbtrl (see docs/deploy.md)"
    exit 0 ;;
  *)
    echo "cbtrl image: unknown role '$role': expected learner, feasibility, actor, discovery-server or cbtrl" >&2
    exit 64 ;;
esac
