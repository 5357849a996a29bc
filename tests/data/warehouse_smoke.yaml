# The warehouse through the whole CBTRL pipeline at a tiny budget, for the
# end-to-end test (tests/apps/test_cli_training.cpp): the four stages in
# progression order, Move shared by two nodes (each stage names its node; the
# second rehearses the first), the
# hand-written SelectNewItem, evaluation on the evaluation layout. Not a result.
method: cbtrl
env: warehouse
tree: ../../trees/warehouse.xml
algorithm: ppo
seed: 1
num_envs: 4
rollout_steps: 32
stages:
  - {controller: Move, setup: MoveToItem, node: MoveToItem, under_tree: false, steps: 512}
  - {controller: Grasp, setup: Grasp, under_tree: false, steps: 512}
  - {controller: Move, setup: MoveToGoal, node: MoveToGoal, under_tree: false, steps: 512, rehearse: [MoveToItem]}
  - {controller: Place, setup: Place, under_tree: false, steps: 512}
scripted: {SelectNewItem: 1562}   # all levels 0, suction off
ppo:
  batch_transitions: 256
  epochs: 1
  minibatch_size: 64
  hidden: [64, 64]              # the configs' 256x256 makes this test 4x slower under ASan
feasibility:
  hidden: [64, 64]
  action_factors: [5, 5, 5, 5, 5, 2]   # as configs/warehouse
  pretrain_updates: 20
  updates_per_collect: 2
  anneal_updates: 20
evaluation:
  setup: task_eval
  episodes: 1
  every: 100000
  final_episodes: 1
  setup_episodes: 4
