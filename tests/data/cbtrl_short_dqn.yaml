# A short CBTRL run with DQN controllers for the distributed system's pacing and
# keep_best test (tests/distributed/test_launch.cpp): tests/data/cbtrl_short.yaml
# with algorithm: dqn, and the Goal stage evaluated three times and ended with its best.
method: cbtrl
env: goal_reach_2d
tree: ../../trees/goal_reach_2d.xml
algorithm: dqn
seed: 1
num_envs: 8
rollout_steps: 64
stages:
  - {controller: Safety, setup: Safety, under_tree: false, steps: 6144}
  - {controller: Goal, setup: task, under_tree: true, steps: 6144}
ppo:
  learning_rate: 3.0e-4
  batch_transitions: 2048
  epochs: 10
  minibatch_size: 64
  hidden: [64, 64]
feasibility:
  hidden: [128, 128]
  pretrain_updates: 300
  updates_per_collect: 50
  gamma_start: 0.9
  gamma_end: 0.999
  anneal_updates: 300
  target_update_interval: 100
  threshold: 0.5               # a margin: the estimator is smooth at the sharp edge of U
  boundary_fraction: 0.25      # oversample label-changing transitions (docs/learning.md)
evaluation:
  episodes: 10
  every: 2048
  final_episodes: 5
  keep_best: true
