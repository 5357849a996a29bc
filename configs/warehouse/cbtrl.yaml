# CBTRL on the warehouse (../shared/specs/warehouse.md, docs/warehouse.md): the
# controllers in progression order, each in its dedicated set-up, the shared Move
# controller masked by the node it stands in for; every estimator pretrained on
# all data so far, the first one on a BTRL run's dataset as in the paper
# (prior_dataset: run configs/warehouse/btrl.yaml first; the path below is where
# scripts/reproduce-warehouse.sh puts it). Budgets fit this 2-core machine, not
# the paper's 6e7-1e8 transitions a policy: docs/results/warehouse says what
# they buy.
method: cbtrl
env: warehouse
tree: trees/warehouse.xml
algorithm: ppo
seed: 1
num_envs: 8
rollout_steps: 128
stages:
  - {controller: Move, setup: MoveToItem, node: MoveToItem, under_tree: false, steps: 60000}
  - {controller: Grasp, setup: Grasp, under_tree: false, steps: 40000}
  - {controller: Move, setup: MoveToGoal, node: MoveToGoal, under_tree: false, steps: 60000}
  - {controller: Place, setup: Place, under_tree: false, steps: 40000}
scripted: {SelectNewItem: 1562}   # all levels 0, suction off
ppo:
  learning_rate: 3.0e-4
  batch_transitions: 2048
  epochs: 4
  minibatch_size: 256
  hidden: [256, 256]
feasibility:
  hidden: [128, 128]
  action_factors: [5, 5, 5, 5, 5, 2]   # wheels, pitch, yaw, extension, suction: one output per level (docs/learning.md)
  pretrain_updates: 20000        # 200 target copies: a value has to travel back along a whole episode
  updates_per_collect: 20
  gamma_start: 0.9
  gamma_end: 0.99
  anneal_updates: 20000
  target_update_interval: 100
  threshold: 0.0
  prior_dataset: runs/warehouse/btrl/seed1/feasibility/transitions.log
evaluation:
  setup: task_eval
  episodes: 10
  every: 1000000
  final_episodes: 1000
