#pragma once
// What a run writes as it trains and when it ends, shared by the single-process
// Trainer and the distributed learner: config.yaml, metrics.csv (a row per
// collect or received batch) and the same scalars as TensorBoard event files
// (tensorboard/), the learning curves, train_summary.json, the final evaluation
// (eval.json, eval.md) and the figures.

#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cbtrl/learner/controller_learner.h"
#include "cbtrl/training/figures.h"
#include "cbtrl/training/run_files.h"
#include "cbtrl/training/run_progress.h"
#include "cbtrl/training/trainer.h"
#include "cbtrl/training/violation_log.h"

namespace cbtrl::report {
class TensorBoardWriter;
}

namespace cbtrl::training {

/// Episodes finished since the last record.
struct EpisodeTotals {
  long episodes = 0, successes = 0, mask_fallbacks = 0;
  double return_sum = 0;
  long violations = 0;
  /// Incomplete episodes (cut at a stage's end) add their violations only.
  static EpisodeTotals of(const std::vector<actors::EpisodeRecord>& episodes);
  EpisodeTotals& operator+=(const EpisodeTotals& o) {
    episodes += o.episodes, successes += o.successes, mask_fallbacks += o.mask_fallbacks;
    return_sum += o.return_sum, violations += o.violations;
    return *this;
  }
  /// What was added since `earlier` (the distributed learner's per-row share of the actors' running totals).
  EpisodeTotals operator-(const EpisodeTotals& earlier) const {
    return {episodes - earlier.episodes, successes - earlier.successes, mask_fallbacks - earlier.mask_fallbacks,
            return_sum - earlier.return_sum, violations - earlier.violations};
  }
};

/// One collect of a stage (or one received batch).
struct StepRecord {
  std::size_t stage = 0;
  long env_steps = 0;         ///< of the whole run so far
  long controller_steps = 0;  ///< of this stage's controller
  long violations = 0;        ///< cumulative, this stage
  EpisodeTotals episodes;     ///< finished since the last record
  double eval_success = -1;   ///< an evaluation at this point; -1: none
  std::uint64_t policy_version = 0, estimator_version = 0;
  std::optional<rl::FeasibilityStats> estimator;  ///< the last estimator update, if the stage has one
  const learner::LearnerStats* learner = nullptr;
};

class RunRecorder {
 public:
  /// Creates run_dir, writes config.yaml and opens metrics.csv; violations.csv
  /// rows carry the environment's observation names. With `resume` (a restarted
  /// learner) it goes on from the finished stages: their metrics rows, learning
  /// curves, summaries and wall time are kept, the rows of any later stage (the
  /// one its predecessor died in) are dropped from metrics.csv.
  RunRecorder(const TrainConfig& config, std::filesystem::path run_dir, std::vector<std::string> observation_names,
              const RunProgress* resume = nullptr);
  ~RunRecorder();
  const std::filesystem::path& runDir() const { return run_dir_; }
  double elapsedSeconds() const;

  /// A new learning curve, named by stageName (controller, or controller/node).
  void beginStage(const std::string& name);
  void record(const StepRecord& step);
  /// Appends the episodes' violations to violations.csv (created at the first one).
  void recordViolations(std::size_t stage, long env_steps, const std::vector<actors::EpisodeRecord>& episodes);
  void endStage(const StageSummary& stage);
  /// Raises an ended stage's violation count to `violations` if that is more: the
  /// distributed learner's count from the actors' final statistics, which the
  /// count seen while the stage ran lags. Never lowered, because a resumed run's
  /// actors are new and report none of the stages an earlier launch finished.
  void raiseStageViolations(std::size_t stage, long violations);

  /// The final evaluation of the run's controllers, then train_summary.json,
  /// eval.json, eval.md and the plots. `stop`, asked between evaluation steps, ends the evaluations early with
  /// actors::EpisodesStopped: nothing is written then.
  TrainSummary finish(RunContext& run, long env_steps, const std::function<bool()>& stop = {});
  /// What a restarted learner needs to go on after `stages_done` stages (the
  /// summaries of those stages, the wall time so far).
  RunProgress progress(std::size_t stages_done, long env_steps, long batches_from_an_earlier_stage,
                       std::map<std::string, std::uint64_t> batches_counted = {}) const;
  /// train_summary.json then says what the prior dataset added.
  void notePrior(const PriorDataset& prior) { summary_.prior = prior; }

 private:
  TrainConfig config_;
  std::filesystem::path run_dir_;
  std::chrono::steady_clock::time_point start_;
  double earlier_seconds_ = 0;  ///< wall time of the run before a restart
  std::optional<CsvWriter> metrics_;
  ViolationLog violations_;
  std::unique_ptr<report::TensorBoardWriter> tensorboard_;
  std::vector<StageCurve> curves_;
  TrainSummary summary_;
};

}  // namespace cbtrl::training
