#pragma once
// A training run's configuration, read from YAML (configs/<env>/<method>.yaml).
// Unknown keys and wrong types are errors naming the file and the key, so that a
// typo never silently falls back to a default. The resolved config (every value,
// defaults included) is written into the run directory.

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "cbtrl/learner/algorithms.h"
#include "cbtrl/rl/feasibility.h"

namespace cbtrl::training {

enum class Method { Standard, Btrl, BtPenalty, Cbtrl };
std::string toString(Method m);

/// One stage of the algorithm: a controller trained for a budget of its own steps.
struct StageConfig {
  std::string controller;
  std::string setup = "task";  ///< the environment's start distribution
  bool under_tree = true;      ///< false: the controller acts at every step (dedicated set-up)
  long steps = 100'000;        ///< transitions of this controller
  std::string reward;          ///< the environment's reward channel; default: the controller ID
  /// A flat set-up's node (by name) when the controller serves several (the
  /// warehouse's Move: MoveToItem or MoveToGoal); default: its first node.
  std::string node;
  /// Flat set-ups: nodes of this controller trained in earlier flat stages whose
  /// set-ups keep running beside this stage's, in every other environment (with
  /// one), masked by their own nodes' estimators. Without it a controller that
  /// serves several nodes is overwritten by its last stage: the warehouse's Move,
  /// trained for MoveToGoal after MoveToItem, reached NearItem in 3.5% of
  /// MoveToItem episodes afterwards, against 59% at the end of its own stage.
  std::vector<std::string> rehearse;
  /// Reward terms of the environment (EnvSpec::reward_terms) scaled in this stage
  /// only, e.g. {static_hit: 0}: the warehouse's Move trains without its -0.1 for
  /// hitting a wall, which pinned it against the first one (docs/warehouse.md).
  /// Empty: the task's rewards.
  std::map<std::string, double> reward_scales;
};

struct FeasibilitySettings {
  rl::FeasibilityConfig estimator;
  int pretrain_updates = 5000;   ///< before the stage of the node starts (all data so far)
  int updates_per_collect = 50;  ///< while the stage runs, on the growing dataset
  float threshold = 0.0f;        ///< U(x) = {u : Q(x,u) >= threshold}
  /// Per action node (by name): its own threshold instead of `threshold`. One
  /// margin does not fit every node: the warehouse's Move needs a wide one to see
  /// the forklift early, Place's one good release is rare in the data.
  std::map<std::string, float> node_thresholds;
  /// The threshold of the node named `node`.
  float thresholdOf(const std::string& node) const {
    const auto it = node_thresholds.find(node);
    return it == node_thresholds.end() ? threshold : it->second;
  }
  /// Also write every collected batch to RUN/feasibility/transitions.log (the
  /// distributed trainer always does), so that another run can use it as a prior.
  bool save_dataset = false;
  /// A transition log (another run's feasibility/transitions.log) added to the
  /// dataset before the first stage: the paper trains CBTRL's first estimator on
  /// data collected by BTRL. Relative: to the working directory, then the config's.
  std::string prior_dataset;
  /// cbtrl train: the dataset and estimators take each batch on a second thread
  /// while the learner learns from it (the same numbers as one after the other).
  bool concurrent = true;
};

struct TrainConfig {
  std::string source;  ///< the file it was read from
  Method method = Method::Cbtrl;
  std::string env = "goal_reach_2d";
  std::string tree;               ///< BT XML file; relative paths are relative to the repository root
  std::string algorithm = "ppo";  ///< a name of learner::algorithms(): ppo | dqn
  std::uint64_t seed = 1;
  int num_envs = 8;
  int rollout_steps = 64;  ///< steps per environment per collect
  std::vector<StageConfig> stages;
  /// Hand-written controllers of the tree: each acts with one fixed action and is
  /// never trained (the warehouse's SelectNewItem, which runs once the item is placed).
  std::map<std::string, int> scripted;
  /// Every registered algorithm's settings, each from the config section of its
  /// name (`ppo:`, `dqn:`); the run uses those of `algorithm`.
  learner::LearnerSettings algorithm_settings;
  FeasibilitySettings feasibility;
  float penalty = 100.0f;           ///< BT-Penalty's P
  int eval_episodes = 50;           ///< periodic evaluations of the full task while training
  std::string eval_setup = "task";  ///< the environment's set-up of evaluations (warehouse: task_eval)
  long eval_every = 10'000;         ///< controller steps between them
  int final_eval_episodes = 1000;
  /// Environments an evaluation runs its episodes in, in parallel. Episode k starts
  /// from the same state whatever this is; only float rounding of the batched
  /// networks can differ, so a result reproduces for a given value.
  int eval_envs = 16;
  /// Greedy episodes of each stage's controller alone in its set-up after the stage
  /// (train_summary.json's setup_eval); 0: none.
  int setup_eval_episodes = 100;
  double success_target = 0.95;  ///< "steps to reach" is measured against it
  bool stop_at_target = false;   ///< end a stage once it is reached
  /// End each evaluated stage with its best policy by the periodic evaluations
  /// instead of its last (training/best_policy.h).
  bool keep_best = false;
  /// Evaluations act with each controller's most probable action (Stable-Baselines3's
  /// evaluate_policy(deterministic=True)); false: they sample, as in training.
  bool eval_deterministic = true;
};

/// A stage's name in summaries and plots: its controller, or "controller/node" for a
/// controller trained in several stages (the warehouse's Move/MoveToItem); a later
/// stage of the same name gets "#2", "#3", ... so that no two stages share one.
std::string stageName(const TrainConfig& config, std::size_t stage);
/// What `stage` rehearses for `node`: the flat stage among `earlier` that trains
/// the same controller for that node, or nullptr.
const StageConfig* rehearsedStage(std::span<const StageConfig> earlier, const StageConfig& stage, const std::string& node);

/// Throws std::runtime_error naming the file and key on any problem.
/// `overrides`: KEY=VALUE assignments applied over the file before it is checked
/// (`--set ppo.learning_rate=1e-4 --set stages[1].steps=50000`; Hydra's
/// `stages.1.steps` works too). Checked like the file's own keys; errors about them
/// name the override.
TrainConfig loadTrainConfig(const std::filesystem::path& path, const std::vector<std::string>& overrides = {});
TrainConfig parseTrainConfig(const std::string& yaml_text, const std::string& source,
                             const std::vector<std::string>& overrides = {});
/// Every value, as YAML that loadTrainConfig reads back unchanged.
std::string toYaml(const TrainConfig& config);

}  // namespace cbtrl::training
