#include "cbtrl/training/run_recorder.h"

#include <algorithm>
#include <cmath>

#include "cbtrl/report/tensorboard.h"

namespace cbtrl::training {

RunRecorder::RunRecorder(const TrainConfig& config, std::filesystem::path run_dir,
                         std::vector<std::string> observation_names)
    : config_(config),
      run_dir_((std::filesystem::create_directories(run_dir), std::move(run_dir))),
      start_(std::chrono::steady_clock::now()),
      metrics_(run_dir_ / "metrics.csv",
               {"stage", "controller", "env_steps", "controller_steps", "wall_seconds", "episodes", "episode_return",
                "success_rate", "violations", "eval_success_rate", "policy_version", "estimator_version",
                "estimator_loss", "feasibility_gamma", "approx_kl", "entropy", "clip_fraction", "mask_fallbacks"}),
      violations_(run_dir_ / "violations.csv", std::move(observation_names)),
      tensorboard_(std::make_unique<report::TensorBoardWriter>(run_dir_ / "tensorboard")) {
  writeFileAtomically(run_dir_ / "config.yaml", toYaml(config_));
}

RunRecorder::~RunRecorder() = default;

double RunRecorder::elapsedSeconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

EpisodeTotals EpisodeTotals::of(const std::vector<actors::EpisodeRecord>& episodes) {
  EpisodeTotals t;
  for (const auto& e : episodes) {
    t.violations += e.violations;  // an episode cut at the end of a stage counts its violations, nothing else
    if (!e.complete) continue;
    ++t.episodes;
    t.successes += e.success;
    t.mask_fallbacks += e.mask_fallbacks;
    t.return_sum += e.episode_return;
  }
  return t;
}

void RunRecorder::beginStage(const std::string& name) { curves_.push_back({name, {}}); }

void RunRecorder::recordViolations(std::size_t stage, long env_steps, const std::vector<actors::EpisodeRecord>& episodes) {
  violations_.record(stage, stageName(config_, stage), env_steps, episodes);
}

void RunRecorder::record(const StepRecord& step) {
  const std::string& controller = config_.stages.at(step.stage).controller;
  const std::string name = stageName(config_, step.stage);
  if (curves_.empty() || curves_.back().controller != name) beginStage(name);
  const long n = step.episodes.episodes;
  const double ret = step.episodes.return_sum, successes = static_cast<double>(step.episodes.successes);
  const long fallbacks = step.episodes.mask_fallbacks;
  const double per = static_cast<double>(std::max(1L, n));
  const bool has_eval = step.eval_success >= 0;
  curves_.back().points.push_back({step.controller_steps, n ? ret / per : std::nan(""), step.eval_success, step.violations});
  const bool updated = step.learner && step.learner->updated;
  metrics_.row({std::to_string(step.stage), controller, std::to_string(step.env_steps), std::to_string(step.controller_steps),
                formatNumber(elapsedSeconds()), std::to_string(n), n ? formatNumber(ret / per) : "",
                n ? formatNumber(successes / per) : "", std::to_string(step.violations),
                has_eval ? formatNumber(step.eval_success) : "", std::to_string(step.policy_version),
                std::to_string(step.estimator_version), step.estimator ? formatNumber(step.estimator->loss) : "",
                step.estimator ? formatNumber(step.estimator->gamma) : "",
                updated ? formatNumber(step.learner->ppo.approx_kl) : "", updated ? formatNumber(step.learner->ppo.entropy) : "",
                updated ? formatNumber(step.learner->ppo.clip_fraction) : "", std::to_string(fallbacks)});
  // The same scalars for TensorBoard, one tag group per stage, against env steps.
  auto& tb = *tensorboard_;
  const std::string prefix = name + "/";
  if (n) {
    tb.scalar(prefix + "episode_return", step.env_steps, ret / per);
    tb.scalar(prefix + "success_rate", step.env_steps, successes / per);
    tb.scalar(prefix + "mask_fallbacks_per_episode", step.env_steps, static_cast<double>(fallbacks) / per);
  }
  tb.scalar(prefix + "violations", step.env_steps, static_cast<double>(step.violations));
  if (has_eval) tb.scalar(prefix + "eval_success_rate", step.env_steps, step.eval_success);
  if (step.estimator) tb.scalar(prefix + "estimator_loss", step.env_steps, step.estimator->loss);
  if (updated) {
    tb.scalar(prefix + "approx_kl", step.env_steps, step.learner->ppo.approx_kl);
    tb.scalar(prefix + "entropy", step.env_steps, step.learner->ppo.entropy);
    tb.scalar(prefix + "clip_fraction", step.env_steps, step.learner->ppo.clip_fraction);
  }
}

void RunRecorder::endStage(const StageSummary& stage) {
  summary_.stages.push_back(stage);
  tensorboard_->flush();
}

void RunRecorder::setStageViolations(std::size_t stage, long violations) { summary_.stages.at(stage).violations = violations; }

TrainSummary RunRecorder::finish(RunContext& run, long env_steps) {
  // A controller trained again later: its earlier stages' set-ups once more, with the final policy.
  for (std::size_t i = 0; i < summary_.stages.size() && config_.setup_eval_episodes > 0; ++i) {
    const auto& stages = config_.stages;
    const bool trained_later = std::any_of(stages.begin() + static_cast<std::ptrdiff_t>(i) + 1, stages.end(),
                                           [&](const StageConfig& s) { return s.controller == stages[i].controller; });
    if (trained_later && !stages[i].under_tree) {
      summary_.stages[i].setup_success_at_end = evaluate(run, setupEvalOptions(config_, i)).success_rate;
    }
  }
  summary_.final_eval = evaluate(run, finalEvalOptions(config_));
  tensorboard_->scalar("final_eval/success_rate", env_steps, summary_.final_eval.success_rate);
  tensorboard_->scalar("final_eval/failure_rate", env_steps, summary_.final_eval.failure_rate);
  tensorboard_->flush();
  summary_.wall_seconds = elapsedSeconds();
  summary_.env_steps = env_steps;
  writeFileAtomically(run_dir_ / "train_summary.json", summary_.toJson(run.config).dump(2) + "\n");
  writeFileAtomically(run_dir_ / "eval.json", toJson(summary_.final_eval).dump(2) + "\n");
  writeFileAtomically(run_dir_ / "eval.md", toMarkdown(summary_.final_eval));
  const std::string title = toString(config_.method) + " seed " + std::to_string(config_.seed);
  writeLearningCurves(run_dir_ / "plots", curves_, title);
  if (config_.env == "warehouse") {
    writeWarehouseTrajectories(run_dir_ / "plots" / "trajectories.png", summary_.final_eval, config_.eval_setup == "task_eval",
                               run.analysis->progressionNames(), title + ": EVALUATION EPISODES");
  }
  if (config_.env == "goal_reach_2d") {
    writeTrajectories(run_dir_ / "plots" / "trajectories.png", summary_.final_eval, title + ": EVALUATION TRAJECTORIES");
    if (run.feasibility) {
      for (const int node : run.feasibility->constraints()) {
        writeFeasibilityMap(run_dir_ / "plots" / ("feasibility_node" + std::to_string(node) + ".png"), run, node,
                            title + ": LEARNED FEASIBILITY OF C_" + std::to_string(node));
      }
    }
  }
  return summary_;
}

}  // namespace cbtrl::training
