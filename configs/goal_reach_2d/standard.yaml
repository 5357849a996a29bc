# Standard RL on goal-reach-2d: one policy, no BT, the flat reward
# -(1[in U] + 1[not in G]) per step, starts from mu. The tree is used only to count
# entries into U as violations of C_Goal.
method: standard
env: goal_reach_2d
tree: trees/goal_reach_2d.xml
algorithm: dqn                 # the paper's choice for the 2D task; ppo is implemented too (its limits here: docs/results/goal_reach_2d)
seed: 1
num_envs: 8
rollout_steps: 64
stages:
  - {controller: Standard, setup: task, under_tree: false, steps: 300000}
dqn:                           # Stable-Baselines3 defaults but these five
  learning_rate: 3.0e-4
  buffer_size: 100000
  batch_size: 128              # steadier than 32 under the cautious mask (docs/results/goal_reach_2d)
  target_update_interval: 1000
  exploration_fraction: 0.5    # epsilon 1 -> 0.05 over half the stage: the way round U is narrow under a cautious mask
  hidden: [64, 64]
ppo:
  learning_rate: 3.0e-4
  batch_transitions: 2048
  epochs: 10
  minibatch_size: 64
  hidden: [64, 64]
evaluation:
  episodes: 50
  every: 10000
  final_episodes: 1000
  keep_best: true              # end each stage with its best evaluated policy and the estimators that masked it
