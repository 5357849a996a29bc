# CBTRL on goal-reach-2d: pi_1 (Safety) in its dedicated set-up, then Q_Goal from
# that data, then pi_2 (Goal) under the full tree, masked by Q_Goal >= threshold
# and Q_Goal refined on the growing dataset while pi_2 trains.
method: cbtrl
env: goal_reach_2d
tree: trees/goal_reach_2d.xml
algorithm: dqn                 # the paper's choice for the 2D task; masked PPO does not solve it yet (cbtrl_ppo.yaml, docs/results/goal_reach_2d)
seed: 1
num_envs: 8
rollout_steps: 64
stages:
  - {controller: Safety, setup: Safety, under_tree: false, steps: 100000}
  - {controller: Goal, setup: task, under_tree: true, steps: 200000}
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
feasibility:
  hidden: [128, 128]
  ensemble: 2                  # Q is the minimum of two estimators: 3 violations over 16 seeds, against 4 on 3 seeds for one
  batch_size: 128              # with the plain max below: half the pretraining time, 17 of seeds 1-20 at the target against 16 (docs/results/goal_reach_2d)
  double_q: false              # the plain max is optimistic, which the expectile 0.95 offsets; with double-Q at batch 128, 10 of 20
  pretrain_updates: 20000      # the whole gamma anneal happens before pi_2 starts
  updates_per_collect: 10       # refinement while pi_2 trains: 50 a collect gave 3-8 violations a seed, 10 gives 0-1
  gamma_start: 0.9
  gamma_end: 0.999
  anneal_updates: 20000
  target_update_interval: 100
  threshold: 0.5               # a margin: the estimator is smooth at the sharp edge of U
  boundary_fraction: 0.25      # oversample label-changing transitions (docs/learning.md)
  hard_fraction: 0.25          # ... and the rows seen to look feasible against their own target
  expectile: 0.95              # err on the infeasible side where the fit cannot follow C's sharp edge (docs/learning.md)
evaluation:
  episodes: 50
  every: 10000
  final_episodes: 1000
  keep_best: true              # end each stage with its best evaluated policy and the estimators that masked it
