# One host, docker compose or podman compose (docs/deploy.md):
#   CBTRL_IMAGE=cbtrl:latest docker compose -f deploy/compose/compose.yaml up --scale actor=3
# The same roles as deploy/k8s: a Discovery Server, the learner and the
# feasibility trainer with a volume each, and actors (scale them). The config is
# one the image carries (/opt/cbtrl/configs); mount your own to train another.
name: cbtrl
x-role-env: &role-env
  CBTRL_RUN_ID: ${CBTRL_RUN_ID:-compose-run-1}
  CBTRL_ACTORS: ${CBTRL_ACTORS:-3}
  CBTRL_DOMAIN: "1"
  CBTRL_DISCOVERY_SERVER: discovery:11811
  CBTRL_NETWORK: udp
services:
  discovery:
    image: ${CBTRL_IMAGE:-cbtrl:latest}
    command: [discovery-server]
  learner:
    image: ${CBTRL_IMAGE:-cbtrl:latest}
    command: [learner, --config, /opt/cbtrl/configs/goal_reach_2d/cbtrl.yaml, --run-dir, /runs/run]
    environment: *role-env
    volumes: [learner-runs:/runs]
    depends_on: [discovery]
  feasibility:
    image: ${CBTRL_IMAGE:-cbtrl:latest}
    command: [feasibility, --config, /opt/cbtrl/configs/goal_reach_2d/cbtrl.yaml, --run-dir, /runs/run]
    environment: *role-env
    volumes: [feasibility-runs:/runs]
    depends_on: [discovery]
  actor:
    image: ${CBTRL_IMAGE:-cbtrl:latest}
    command: [actor, --config, /opt/cbtrl/configs/goal_reach_2d/cbtrl.yaml, --run-dir, /tmp/run]
    environment:
      <<: *role-env
      CBTRL_ACTOR_FROM_HOSTNAME: "1"
    deploy: {replicas: 3}
    depends_on: [discovery]
volumes:
  learner-runs: {}
  feasibility-runs: {}
