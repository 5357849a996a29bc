# The feasibility trainer restart test (tests/distributed/test_launch.cpp): tests/data/cbtrl_short.yaml
# with a Goal stage long enough to kill the trainer in it.
method: cbtrl
env: goal_reach_2d
tree: ../../trees/goal_reach_2d.xml
algorithm: ppo
seed: 1
num_envs: 8
rollout_steps: 64
stages:
  - {controller: Safety, setup: Safety, under_tree: false, steps: 16000}
  - {controller: Goal, setup: task, under_tree: true, steps: 32768}
ppo:
  learning_rate: 3.0e-4
  batch_transitions: 2048
  epochs: 10
  minibatch_size: 64
  hidden: [64, 64]
feasibility:
  hidden: [128, 128]
  pretrain_updates: 1000
  updates_per_collect: 50
  gamma_start: 0.9
  gamma_end: 0.999
  anneal_updates: 1000
  target_update_interval: 100
  threshold: 0.5               # a margin: the estimator is smooth at the sharp edge of U
  boundary_fraction: 0.25      # oversample label-changing transitions (docs/learning.md)
evaluation:
  episodes: 10
  every: 16384
  final_episodes: 40
