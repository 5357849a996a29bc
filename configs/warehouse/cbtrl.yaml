# CBTRL on the warehouse: the stages and budgets of configs/warehouse/btrl.yaml,
# each controller masked by the estimator of its node (the shared Move controller
# by the node its stage names); every estimator is pretrained on all data so far,
# the first one on a BTRL run's dataset as in the paper (prior_dataset: run
# configs/warehouse/btrl.yaml first; scripts/reproduce-warehouse.sh sets the path).
method: cbtrl
env: warehouse
tree: trees/warehouse.xml
algorithm: ppo
seed: 1
num_envs: 16
rollout_steps: 128
# Move serves MoveToItem and MoveToGoal: its second stage keeps MoveToItem's
# set-up running in every other environment (rehearse); trained for MoveToGoal
# alone, it forgot MoveToItem (59% -> 3.5%, docs/results/warehouse).
# Move trains without the task's -0.1 for hitting a wall or shelf (reward_scales:
# static_hit 0): with it PPO settles against the first wall it touches, where it
# pays nothing more (BTRL's Move to item alone, seed 1: 60.5-66% -> 76.5%; CBTRL
# 56% -> 72%; without the forklift 27-79% over seeds 1-3 at gamma 0.999, seed 2 98.5-100% without the term); a second
# stage that brings it back undoes the gain (docs/results/warehouse, change 14).
# forklift_zone 9: a metre within 5.3 m of the forklift's route counts 10 in Move's
# distance, so that its potential leads round the forklift along the walls (CBTRL
# seeds 1 / 2 under the tree: 42.1 / 38.0% -> 68.1 / 75.2%, emergency stops 53 / 58%
# -> 25 / 22%; docs/results/warehouse, change 16).
stages:
  - {controller: Move, setup: MoveToItem, node: MoveToItem, under_tree: false, steps: 2000000, reward_scales: {static_hit: 0, forklift_zone: 9}}
  - {controller: Grasp, setup: Grasp, under_tree: false, steps: 1500000}   # BTRL seed 1 alone: 77.5% at 5e5, 94.5% at 1.5e6, with the starts at NearItem's edge (docs/results/warehouse, change 12)
  - {controller: Move, setup: MoveToGoal, node: MoveToGoal, under_tree: false, steps: 10000000, rehearse: [MoveToItem], reward_scales: {static_hit: 0, forklift_zone: 9}}   # BTRL seed 1 alone at 10M: 73.5%, 34.5-42% with the hit penalty (docs/results/warehouse)
  - {controller: Place, setup: Place, under_tree: false, steps: 4000000}   # Place alone, seed 1: BTRL 38.5% at 1e6, 92.5% at 4e6; CBTRL 58% and 95.5% (docs/results/warehouse, change 15)
scripted: {SelectNewItem: 1562}   # all levels 0, suction off
ppo:
  learning_rate: 3.0e-4
  gamma: 0.995                   # Move's episodes run 300+ steps
  batch_transitions: 2048
  epochs: 4
  minibatch_size: 256
  hidden: [128, 128]
  head: factored                 # 27 logits, one per level of the five joints and the suction (docs/learning.md)
  normalise_rewards: true        # the rewards are 1e-3 a step beside 0.1 hits and 0.5 arrivals
feasibility:
  hidden: [128, 128]
  action_factors: [25, 5, 5, 5, 2]   # both wheels jointly (25), pitch, yaw, extension, suction
  condition_on_last_factor: true     # the motion terms once per suction level (80 outputs): a release is safe only with the cup still (CBTRL Place alone, seed 1: 71.5% -> 99.5%; docs/results/warehouse, change 9)
  pretrain_updates: 20000        # 200 target copies: a value has to travel back along a whole episode
  updates_per_collect: 20
  gamma_start: 0.9
  gamma_end: 0.995               # the forklift must be foreseen well ahead (docs/results/warehouse)
  anneal_updates: 20000
  target_update_interval: 100
  boundary_fraction: 0.25        # oversample the transitions that leave or enter C (docs/learning.md)
  operating_fraction: 0.5        # and those of the node's own operating region: Place acts in under a tenth of the data (Place alone on all of BTRL's: 23% -> 84.5%, docs/results/warehouse)
  finishing_fraction: 0.1         # and those that end an episode inside C (a placement): the boundary share drew the drops far more often, and the mask refused 2,686 of BTRL's 2,687 placing releases (CBTRL Place alone, seed 1: 0% -> 55%; docs/results/warehouse, change 11)
  threshold: 0.85                # a margin: at 0.5 the Move mask closed about 1 s before the forklift came within 3.7 m (docs/results/warehouse)
  node_thresholds: {Place: 0.0}  # the paper's: at 0.85 Place's mask refused the release at 99% of the states where the item lay at the placing point, still (CBTRL seed 1 under the tree: 267 of 288 Place episodes timed out; Place alone 48% -> 64.5%; docs/results/warehouse, change 13)
  prior_dataset: runs/warehouse/btrl/seed1/feasibility/transitions.log
evaluation:
  setup: task_eval
  deterministic: false           # sample, as in training: a greedy Place never lets go (BTRL seed 1, Place alone: 0.5% greedy, 53% sampled; docs/results/warehouse)
  episodes: 50
  every: 100000000               # no periodic evaluations: the stages run in their own set-ups
  final_episodes: 1000
  setup_episodes: 200
