#pragma once
// One stage of the paper's algorithm as both schedules run it: the single-process
// `cbtrl train` (training::Trainer), which collects its own batches, and the
// distributed learner, which receives them from actor processes. Either feeds the
// stage its controller's batches; the stage learns from each, evaluates every
// eval_every controller steps, offers the policy to keep_best, records a metrics
// row, and at its end puts the kept policy back, evaluates the controller in its
// set-up and writes the stage's summary. What differs between the schedules
// (where the estimators are, how a kept estimator is restored) comes in as hooks.

#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

#include "cbtrl/learner/controller_learner.h"
#include "cbtrl/training/best_policy.h"
#include "cbtrl/training/run_recorder.h"
#include "cbtrl/training/run_setup.h"
#include "cbtrl/training/trainer.h"

namespace cbtrl::training {

/// What the schedule tells the stage about the estimators.
struct EstimatorReport {
  std::uint64_t version = 0;                  ///< of the stage's first constrained node; 0 if none
  std::optional<rl::FeasibilityStats> stats;  ///< its last update, if known here
};

struct StageHooks {
  /// Called before the stage reads the estimators (an evaluation, keep_best): the
  /// single-process trainer waits for its background worker there.
  std::function<void()> before_estimators_read;
  /// The estimators' state for a metrics row; unset: the version held by run.feasibility.
  std::function<EstimatorReport()> estimators;
  /// Puts the kept policy and its estimators back when the stage ends; unset:
  /// BestPolicy::restore into the run's learner and feasibility trainer. The
  /// distributed learner restores the policy and hands the estimators back to the
  /// feasibility trainer, the one writer of their versions. Returns false if
  /// nothing was kept.
  std::function<bool(const BestPolicy&, learner::ControllerLearner&)> restore_kept;
};

class StageLoop {
 public:
  /// Begins stage `stage` of run.config: a new learning curve in `recorder`.
  StageLoop(RunContext& run, RunRecorder& recorder, std::size_t stage, StageHooks hooks = {});

  std::size_t index() const { return stage_; }
  learner::ControllerLearner& learner() { return learner_; }
  const std::vector<int>& constrained() const { return constrained_; }
  const StageSummary& summary() const { return summary_; }
  /// The last periodic evaluation's success rate; -1 before the first.
  double lastEvaluation() const { return last_eval_; }
  /// The controller-step budget is spent, or (stop_at_target) the target was reached.
  bool finished() const;

  /// Learns from one batch of this stage, returns what the learner did. Progress for
  /// the learner's schedules counts the batch's own steps as consumed.
  learner::LearnerStats learn(const rl::TransitionBatch& batch);
  /// Episodes finished (or cut) since the last call: counted in the next row and
  /// in the stage's violations.
  void addEpisodes(const EpisodeTotals& episodes);
  /// After learn(): evaluates if eval_every controller steps have passed since the
  /// last evaluation (then offers the policy to keep_best), and writes a metrics
  /// row. `run_env_steps`: environment steps of the whole run so far.
  void record(const learner::LearnerStats& stats, long run_env_steps);

  /// Ends the stage: the kept policy back (keep_best), the set-up evaluation (unless
  /// `evaluate_in_setup` is false: a run stopped by a signal), the stage's summary
  /// into the recorder. `env_steps`: of this stage (the distributed learner counts
  /// what it received, the trainer what it collected).
  const StageSummary& end(long env_steps, bool evaluate_in_setup = true);

 private:
  EstimatorReport estimatorReport() const;

  RunContext& run_;
  RunRecorder& recorder_;
  std::size_t stage_;
  StageHooks hooks_;
  learner::ControllerLearner& learner_;
  std::vector<int> constrained_;
  bool evaluates_;  ///< under the tree (or standard RL): dedicated set-ups are not the task
  std::chrono::steady_clock::time_point start_;
  StageSummary summary_;
  EpisodeTotals pending_;  ///< episodes since the last row
  long next_eval_;
  double last_eval_ = -1;
  BestPolicy best_;
};

}  // namespace cbtrl::training
