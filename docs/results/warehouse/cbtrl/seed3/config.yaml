method: cbtrl
env: warehouse
tree: trees/warehouse.xml
algorithm: ppo
seed: 3
num_envs: 16
rollout_steps: 128
penalty: 100
stages:
  - controller: Move
    setup: MoveToItem
    under_tree: false
    steps: 2000000
    reward: Move
    node: MoveToItem
    reward_scales: {forklift_zone: 9, static_hit: 0}
  - controller: Grasp
    setup: Grasp
    under_tree: false
    steps: 1500000
    reward: Grasp
  - controller: Move
    setup: MoveToGoal
    under_tree: false
    steps: 10000000
    reward: Move
    node: MoveToGoal
    rehearse: [MoveToItem]
    reward_scales: {forklift_zone: 9, static_hit: 0}
  - controller: Place
    setup: Place
    under_tree: false
    steps: 4000000
    reward: Place
scripted:
  SelectNewItem: 1562
ppo:
  learning_rate: 0.000300000014
  gamma: 0.995000005
  gae_lambda: 0.949999988
  clip_coef: 0.200000003
  clip_value_loss: true
  entropy_coef: 0
  value_coef: 0.5
  max_grad_norm: 0.5
  epochs: 4
  minibatch_size: 256
  normalise_advantages: true
  target_kl: 0
  hidden: [128, 128]
  head: factored
  batch_transitions: 2048
  anneal_learning_rate: true
  max_policy_lag: 1
  normalise_rewards: true
  exploration_initial: 0
  exploration_final: 0
  exploration_fraction: 0.5
dqn:
  hidden: [64, 64]
  learning_rate: 9.99999975e-05
  gamma: 0.99000001
  batch_size: 32
  buffer_size: 100000
  learning_starts: 100
  train_frequency: 4
  target_update_interval: 1000
  tau: 1
  exploration_fraction: 0.100000001
  exploration_initial: 1
  exploration_final: 0.0500000007
  max_grad_norm: 10
  double_q: true
  huber_loss: true
feasibility:
  hidden: [128, 128]
  learning_rate: 0.00100000005
  batch_size: 256
  gamma_start: 0.899999976
  gamma_end: 0.995000005
  anneal_updates: 20000
  target_update_interval: 100
  max_grad_norm: 10
  boundary_fraction: 0.25
  double_q: true
  action_factors: [25, 5, 5, 5, 2]
  condition_on_last_factor: true
  concurrent: true
  expectile: 0.5
  clamp_bootstrap: false
  hard_fraction: 0
  operating_fraction: 0.5
  finishing_fraction: 0.100000001
  ensemble: 1
  pretrain_updates: 20000
  updates_per_collect: 20
  threshold: 0.850000024
  node_thresholds:
    Place: 0
  save_dataset: false
  prior_dataset: runs/warehouse/btrl/seed3/feasibility/transitions.log
evaluation:
  episodes: 50
  setup: task_eval
  every: 100000000
  final_episodes: 1000
  envs: 16
  setup_episodes: 200
  success_target: 0.94999999999999996
  stop_at_target: false
  keep_best: false
  deterministic: false
