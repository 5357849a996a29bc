#pragma once
// Evaluation of a run's controllers on the full task: the paper's table (steps to
// complete, success / timeout / failure rates, violations per constraint).

#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cbtrl/training/run_setup.h"

namespace cbtrl::training {

struct EvalOptions {
  int episodes = 1000;
  std::uint64_t seed = 20261213;
  bool with_pc = false;         ///< mask with the feasibility estimators ("w. pc")
  int record_trajectories = 0;  ///< keep the states of the first K episodes
  /// The environment's set-up; empty: the config's evaluation set-up.
  std::string setup;
  /// >= 0: stage `stage`'s controller acts alone in its own set-up (the subtask's
  /// goal is success), as in its training; -1: the full task under the tree.
  int stage = -1;
  /// Asked between steps: true ends the evaluation with actors::EpisodesStopped.
  std::function<bool()> stop;
};

struct ViolationStat {
  long count = 0;           ///< violating transitions
  double episodes_pct = 0;  ///< % of episodes with at least one
};

/// Where the evaluation's time went and where its episodes ended, by the node
/// that acted (a timeout in MoveToGoal is a Move that never arrived).
struct NodeOutcome {
  std::string node;
  double steps_pct = 0;                           ///< % of all evaluation steps this node acted
  int successes = 0, timeouts = 0, failures = 0;  ///< episodes whose last step it acted
  double fallback_pct = 0;                        ///< % of its steps whose mask allowed no action (it took the estimator's best)
};

/// One evaluation episode, as <eval>_episodes.csv lists it: where it began, where
/// and how it ended (the diagnosis the rates alone cannot give).
struct EpisodeOutcome {
  std::string outcome;  ///< "success", "timeout" or "failure"
  int steps = 0;
  std::string end_node;  ///< the node that acted at its last step ("(none)" if none)
  double episode_return = 0;
  int violations = 0;
  std::vector<double> start_state, end_state;  ///< EvalResult::state_columns
};

struct EvalResult {
  std::string method;
  bool with_pc = false;
  int episodes = 0;
  double success_rate = 0, timeout_rate = 0, failure_rate = 0;
  double steps_mean = 0, steps_sd = 0;              ///< over successful episodes
  std::map<std::string, ViolationStat> violations;  ///< by blamed condition
  long mask_fallbacks = 0;
  long env_steps = 0;
  std::vector<NodeOutcome> by_node;  ///< in the order of progression; nodes that never acted left out
  std::vector<actors::EpisodeRecord> trajectories;
  std::vector<std::string> state_columns;        ///< the environment's (EnvSpec::state_columns)
  std::vector<EpisodeOutcome> episode_outcomes;  ///< every episode, in order
};

EvalResult evaluate(RunContext& run, const EvalOptions& options);
/// The table's violation columns: the paper's order (HaveItem, NearItem, AtGoal,
/// Safe), then any other condition.
std::vector<std::string> violationColumns(const std::set<std::string>& conditions);
std::vector<std::string> violationColumns(const EvalResult& r);

/// The evaluations while training (config.eval_episodes, masked for CBTRL) and
/// the final one (config.final_eval_episodes, 20 recorded trajectories).
EvalOptions periodicEvalOptions(const TrainConfig& config);
EvalOptions finalEvalOptions(const TrainConfig& config);
/// Stage `stage`'s controller alone in its set-up (config.setup_eval_episodes, greedy,
/// masked for CBTRL): how often it reaches its subtask's goal.
EvalOptions setupEvalOptions(const TrainConfig& config, std::size_t stage);

nlohmann::json toJson(const EvalResult& result);
/// The paper-style table, as Markdown.
std::string toMarkdown(const EvalResult& result);
/// Every episode, one row each: episode, outcome, steps, end_node, return,
/// violations, then start_<column> and end_<column> for each state column.
std::string episodesCsv(const EvalResult& result);

}  // namespace cbtrl::training
