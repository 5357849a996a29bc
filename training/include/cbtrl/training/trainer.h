#pragma once
// The coordinator of the paper's algorithm in one process: controllers are trained
// in progression order; before a node's controller trains, its feasibility
// estimator Q_i is trained on all data so far; while it trains, Q_i keeps being
// refined on the growing dataset and the actors mask with the newest version.
// The same actor, learner and feasibility components run in the distributed system.

#include <atomic>
#include <filesystem>
#include <optional>
#include <functional>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "cbtrl/training/evaluation.h"
#include "cbtrl/training/train_config.h"

namespace cbtrl::training {

struct Progress {
  std::string controller;
  long controller_steps = 0, stage_steps = 0;
  double steps_per_second = 0;
  double success_rate = -1;  ///< last evaluation, -1 if none yet
  long violations = 0;
  double eta_seconds = 0;
  int final_evaluation_episodes = 0;  ///< > 0: every stage is done, the final evaluation of that many episodes begins
};

struct StageSummary {
  std::string controller;
  long controller_steps = 0;
  long env_steps = 0;
  long violations = 0;        ///< of its convergence sets, during its training
  long steps_to_target = -1;  ///< controller steps when the evaluation first reached the target
  /// The run's wall seconds then (from its start: earlier stages and this stage's
  /// estimator pretraining included); -1 if never.
  double run_seconds_to_target = -1;
  double final_success = -1;
  double wall_seconds = 0;
  /// With evaluation.keep_best: the periodic evaluation of the policy the stage
  /// ended with, and when it was made (-1: the last policy was kept).
  double kept_success = -1;
  long kept_at_steps = -1;
  /// The controller alone in its set-up after the stage (setupEvalOptions): share
  /// of episodes that reached the subtask's goal; -1: not evaluated.
  double setup_success = -1;
  int setup_episodes = 0;
  /// The same evaluation at the end of the run, for a controller trained again in
  /// a later stage (the warehouse's Move): what the later stage left of this one.
  double setup_success_at_end = -1;
};

/// The figures of a stage that train_summary.json (under its stage's name) and
/// progress.json both hold, under the same keys: controller_steps, env_steps,
/// violations, steps_to_target, run_seconds_to_target, final_eval_success,
/// wall_seconds.
nlohmann::ordered_json stageFigures(const StageSummary& stage);
/// Reads those keys back into `stage` (progress.json of an earlier version wrote
/// final_eval_success as final_success, and had no run_seconds_to_target).
void readStageFigures(const nlohmann::json& figures, StageSummary& stage);

/// Where a run stopped before its end: the checkpoints then hold the stopped
/// stage's partial policy, which `cbtrl eval` says. RUN/interrupted.json.
struct Interruption {
  std::size_t stage = 0;
  std::string stage_name;
  long controller_steps = 0;  ///< of the stage's budget, when it stopped
  long stage_steps = 0;
  /// "stage 1 (Goal) at 5120 of 16000 steps", for messages.
  std::string describe() const;
  nlohmann::ordered_json toJson() const;
};
void writeInterruption(const std::filesystem::path& run_dir, const Interruption& at);
/// The run's interruption, if it was interrupted; throws naming the file if it is malformed.
std::optional<Interruption> readInterruption(const std::filesystem::path& run_dir);

struct TrainSummary {
  std::vector<StageSummary> stages;
  double wall_seconds = 0;
  long env_steps = 0;
  EvalResult final_eval;
  PriorDataset prior;  ///< what feasibility.prior_dataset added
  /// Stopped by a request before its end: no final evaluation, interrupted.json written.
  std::optional<Interruption> interrupted;
  /// Stopped by a request in the final evaluation: every stage is done and saved,
  /// nothing evaluated or summarised (`cbtrl eval RUN` evaluates the checkpoints).
  bool final_evaluation_stopped = false;
  nlohmann::ordered_json toJson(const TrainConfig& config) const;
};

class Trainer {
 public:
  using ProgressFn = std::function<void(const Progress&)>;
  /// `stop` (may be null), when it turns true, ends the run after the batch in
  /// hand: the stage's partial policy is saved with the finished stages' and the
  /// interruption written (RUN/interrupted.json), as the distributed learner does.
  Trainer(TrainConfig config, std::filesystem::path run_dir, ProgressFn progress = {}, const std::atomic<bool>* stop = nullptr);
  /// Runs every stage, writes the run directory, returns the summary.
  TrainSummary run();

 private:
  TrainConfig config_;
  std::filesystem::path run_dir_;
  ProgressFn progress_;
  const std::atomic<bool>* stop_;
};

/// After stage `stage`: its controller alone in its set-up
/// (config.setup_eval_episodes episodes; none if 0), into summary.setup_*.
void evaluateInSetup(RunContext& run, std::size_t stage, StageSummary& summary);

/// Saves every learner and (with `estimators`) estimator of a run into run_dir/checkpoints.
void saveCheckpoints(const RunContext& run, const std::filesystem::path& run_dir, bool estimators = true);
/// Loads them back (the run's config must be the one they were trained with).
void loadCheckpoints(RunContext& run, const std::filesystem::path& run_dir);

}  // namespace cbtrl::training
