#include "cbtrl/training/stage_loop.h"

#include <algorithm>

namespace cbtrl::training {

namespace {
double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

StageLoop::StageLoop(RunContext& run, RunRecorder& recorder, std::size_t stage, StageHooks hooks)
    : run_(run),
      recorder_(recorder),
      stage_(stage),
      hooks_(std::move(hooks)),
      learner_(*run.learners.at(run.config.stages.at(stage).controller)),
      constrained_(constrainedNodes(run, stage)),
      evaluates_(run.config.stages[stage].under_tree || run.config.method == Method::Standard),
      start_(std::chrono::steady_clock::now()),
      next_eval_(run.config.eval_every) {
  summary_.controller = run.config.stages[stage].controller;
  recorder_.beginStage(stageName(run.config, stage));
}

bool StageLoop::finished() const {
  return summary_.controller_steps >= run_.config.stages[stage_].steps ||
         (run_.config.stop_at_target && summary_.steps_to_target >= 0);
}

learner::LearnerStats StageLoop::learn(const rl::TransitionBatch& batch) {
  const long budget = run_.config.stages[stage_].steps;
  const long consumed = summary_.controller_steps + learner_.ownSteps(batch);
  const float progress = std::min(1.0f, static_cast<float>(consumed) / static_cast<float>(budget));
  const learner::LearnerStats stats = learner_.learn(batch, progress);
  summary_.controller_steps += stats.transitions;  // stale ones (older than the policy lag) do not count
  return stats;
}

void StageLoop::addEpisodes(const EpisodeTotals& episodes) {
  pending_ += episodes;
  summary_.violations += episodes.violations;
}

EstimatorReport StageLoop::estimatorReport() const {
  if (hooks_.estimators) return hooks_.estimators();
  EstimatorReport r;
  if (!constrained_.empty()) r.version = run_.feasibility->version(constrained_.front());
  return r;
}

void StageLoop::record(const learner::LearnerStats& stats, long run_env_steps) {
  StepRecord step;
  step.stage = stage_;
  step.env_steps = run_env_steps;
  step.controller_steps = summary_.controller_steps;
  step.violations = summary_.violations;
  step.episodes = pending_;
  pending_ = {};
  if (evaluates_ && summary_.controller_steps >= next_eval_) {
    next_eval_ += run_.config.eval_every;
    if (hooks_.before_estimators_read) hooks_.before_estimators_read();
    last_eval_ = step.eval_success = evaluate(run_, periodicEvalOptions(run_.config)).success_rate;
    if (last_eval_ >= run_.config.success_target && summary_.steps_to_target < 0) {
      summary_.steps_to_target = summary_.controller_steps;
      summary_.run_seconds_to_target = recorder_.elapsedSeconds();
    }
    if (run_.config.keep_best) best_.offer(learner_, run_.feasibility.get(), constrained_, last_eval_, summary_.controller_steps);
  }
  step.policy_version = learner_.version();
  const EstimatorReport estimators = estimatorReport();
  step.estimator_version = estimators.version;
  step.estimator = estimators.stats;
  step.learner = &stats;
  recorder_.record(step);
}

const StageSummary& StageLoop::end(long env_steps, bool evaluate_in_setup) {
  summary_.env_steps = env_steps;
  summary_.final_success = last_eval_;
  if (run_.config.keep_best) {
    if (hooks_.before_estimators_read) hooks_.before_estimators_read();
    const bool kept =
        hooks_.restore_kept ? hooks_.restore_kept(best_, learner_) : best_.restore(learner_, run_.feasibility.get());
    if (kept) summary_.kept_success = best_.success(), summary_.kept_at_steps = best_.controllerSteps();
  }
  summary_.wall_seconds = secondsSince(start_);
  if (evaluate_in_setup) evaluateInSetup(run_, stage_, summary_);
  recorder_.endStage(summary_);
  return summary_;
}

}  // namespace cbtrl::training
