# CBTRL on goal-reach-2d with masked PPO for both controllers: the stages, estimator
# and budgets of cbtrl.yaml, the best PPO recipe measured so far (issue 16; it does
# not meet the target: docs/results/goal_reach_2d/README.md, "Masked PPO").
# - The mask must leave the way round U open: at threshold 0.5 the estimator
#   learned from PPO's pi_1 data refuses 99.8% of the feasible actions beside U on
#   seed 1 (cbtrl check-estimator), and pi_2 never reaches the goal; at 0 it can.
# - PPO never meets the goal by itself (4.7% of uniformly random episodes do):
#   exploration mixes uniform allowed actions into the behaviour (ppo.exploration_*,
#   its probability in log_prob, so the ratio corrects for it).
# - Evaluations sample, as training does: a policy whose samples reach the goal in
#   99.7% of episodes reached it in 0.7% with its most probable action.
method: cbtrl
env: goal_reach_2d
tree: trees/goal_reach_2d.xml
algorithm: ppo
seed: 1
num_envs: 8
rollout_steps: 64
stages:
  - {controller: Safety, setup: Safety, under_tree: false, steps: 100000}
  - {controller: Goal, setup: task, under_tree: true, steps: 200000}
ppo:
  learning_rate: 3.0e-4
  batch_transitions: 2048
  epochs: 10
  minibatch_size: 64
  hidden: [64, 64]
  normalise_rewards: true        # returns of -d/13 a step for 200 steps are about -100
  entropy_coef: 0.01             # CleanRL's default
  exploration_initial: 1.0       # uniform over the allowed actions at first ...
  exploration_final: 0.0
  exploration_fraction: 0.25     # ... annealed to pi alone over a quarter of each stage
feasibility:
  hidden: [128, 128]
  ensemble: 2
  pretrain_updates: 20000
  updates_per_collect: 10
  gamma_start: 0.9
  gamma_end: 0.999
  anneal_updates: 20000
  target_update_interval: 100
  threshold: 0.0                 # the paper's Q >= 0: 0.5 closes the way round for PPO
  boundary_fraction: 0.25
  hard_fraction: 0.25
  expectile: 0.93
evaluation:
  episodes: 50
  every: 10000
  final_episodes: 1000
  keep_best: true
  deterministic: false           # sample, as in training (see above)
