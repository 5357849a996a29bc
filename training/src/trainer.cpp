#include "cbtrl/training/trainer.h"

#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>

#include <nlohmann/json.hpp>

#include "cbtrl/feasibility/transition_log.h"
#include "cbtrl/io/bounded_file.h"
#include "cbtrl/training/background_worker.h"
#include "cbtrl/training/run_files.h"
#include "cbtrl/training/run_recorder.h"
#include "cbtrl/training/stage_loop.h"

namespace cbtrl::training {

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

nlohmann::ordered_json stageFigures(const StageSummary& s) {
  return {{"controller_steps", s.controller_steps},
          {"env_steps", s.env_steps},
          {"violations", s.violations},
          {"steps_to_target", s.steps_to_target},
          {"run_seconds_to_target", s.run_seconds_to_target},
          {"final_eval_success", s.final_success},
          {"wall_seconds", s.wall_seconds}};
}

void readStageFigures(const nlohmann::json& j, StageSummary& s) {
  s.controller_steps = j.at("controller_steps").get<long>();
  s.env_steps = j.at("env_steps").get<long>();
  s.violations = j.at("violations").get<long>();
  s.steps_to_target = j.at("steps_to_target").get<long>();
  s.run_seconds_to_target = j.value("run_seconds_to_target", -1.0);
  s.final_success =
      j.contains("final_eval_success") ? j.at("final_eval_success").get<double>() : j.at("final_success").get<double>();
  s.wall_seconds = j.at("wall_seconds").get<double>();
}

nlohmann::ordered_json TrainSummary::toJson(const TrainConfig& config) const {
  nlohmann::ordered_json j;
  j["method"] = training::toString(config.method);
  j["algorithm"] = config.algorithm;
  j["seed"] = config.seed;
  j["wall_seconds"] = wall_seconds;
  j["env_steps"] = env_steps;
  if (!prior.path.empty()) {
    j["prior_dataset"] = {{"path", prior.path},
                          {"batches", prior.batches},
                          {"transitions", prior.transitions},
                          {"torn_bytes", prior.torn_bytes},
                          {"identity_checked", prior.identity_checked}};
  }
  nlohmann::ordered_json controllers = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < stages.size(); ++i) {
    const StageSummary& s = stages[i];
    // A controller trained in several stages (the warehouse's Move) gets a key per stage.
    controllers[stageName(config, i)] = stageFigures(s);
    if (s.setup_success >= 0) {
      controllers[stageName(config, i)]["setup_eval"] = {{"success", s.setup_success}, {"episodes", s.setup_episodes}};
      if (s.setup_success_at_end >= 0) controllers[stageName(config, i)]["setup_eval"]["at_end"] = s.setup_success_at_end;
    }
    if (config.keep_best && s.kept_at_steps >= 0) {
      controllers[stageName(config, i)]["kept_best"] = {{"eval_success", s.kept_success}, {"controller_steps", s.kept_at_steps}};
    }
  }
  j["controllers"] = controllers;
  j["success_target"] = config.success_target;
  j["final_eval"] = training::toJson(final_eval);
  return j;
}

Trainer::Trainer(TrainConfig config, std::filesystem::path run_dir, ProgressFn progress, const std::atomic<bool>* stop)
    : config_(std::move(config)), run_dir_(std::move(run_dir)), progress_(std::move(progress)), stop_(stop) {}

void evaluateInSetup(RunContext& run, std::size_t stage, StageSummary& summary) {
  if (run.config.setup_eval_episodes <= 0) return;
  const EvalResult r = evaluate(run, setupEvalOptions(run.config, stage));
  summary.setup_success = r.success_rate;
  summary.setup_episodes = r.episodes;
}

void saveCheckpoints(const RunContext& run, const std::filesystem::path& run_dir, bool estimators) {
  for (const auto& [id, l] : run.learners) saveNetworks(run_dir / "checkpoints" / (id + ".ckpt"), l->snapshots());
  if (run.feasibility && estimators) {
    for (const int node : run.feasibility->constraints()) {
      saveNetworks(run_dir / "checkpoints" / ("estimator_node" + std::to_string(node) + ".ckpt"),
                   {run.feasibility->snapshot(node)});
    }
  }
}

void loadCheckpoints(RunContext& run, const std::filesystem::path& run_dir) {
  for (auto& [id, l] : run.learners) l->load(loadNetworks(run_dir / "checkpoints" / (id + ".ckpt")));
  if (run.feasibility) {
    for (const int node : run.feasibility->constraints()) {
      const auto nets = loadNetworks(run_dir / "checkpoints" / ("estimator_node" + std::to_string(node) + ".ckpt"));
      if (nets.size() != 1)
        throw nn::SnapshotError("estimator checkpoint of node " + std::to_string(node) + " holds " + std::to_string(nets.size()) +
                                " networks");
      run.feasibility->load(node, nets[0]);
    }
  }
}

std::string Interruption::describe() const {
  return "stage " + std::to_string(stage) + " (" + stage_name + ") at " + std::to_string(controller_steps) + " of " +
         std::to_string(stage_steps) + " steps";
}

nlohmann::ordered_json Interruption::toJson() const {
  nlohmann::ordered_json j;
  j["stage"] = stage;
  j["stage_name"] = stage_name;
  j["controller_steps"] = controller_steps;
  j["stage_steps"] = stage_steps;
  return j;
}

void writeInterruption(const std::filesystem::path& run_dir, const Interruption& at) {
  writeFileAtomically(run_dir / "interrupted.json", at.toJson().dump(2) + "\n");
}

std::optional<Interruption> readInterruption(const std::filesystem::path& run_dir) {
  const std::filesystem::path path = run_dir / "interrupted.json";
  if (!std::filesystem::exists(path)) return std::nullopt;
  try {
    const auto j = nlohmann::json::parse(io::readRegularFile(path, 1 << 16, "an interruption record"));
    return Interruption{j.at("stage").get<std::size_t>(), j.at("stage_name").get<std::string>(),
                        j.at("controller_steps").get<long>(), j.at("stage_steps").get<long>()};
  } catch (const std::exception& e) {
    throw std::runtime_error(path.string() + ": not a run's interruption record: " + e.what());
  }
}

TrainSummary Trainer::run() {
  const auto start = Clock::now();
  auto ctx = makeRunContext(config_);
  RunContext& run = *ctx;
  // The prior dataset first: one that is not this run's data stops the run before
  // anything of it is written.
  PriorDataset prior = loadPriorDataset(run);
  RunRecorder recorder(run.config, run_dir_, run.spec.observation_names);
  recorder.notePrior(prior);
  std::optional<feasibility::TransitionLog> dataset_log;
  if (config_.feasibility.save_dataset && run.feasibility) {
    std::filesystem::create_directories(run_dir_ / "feasibility");
    std::filesystem::remove(run_dir_ / "feasibility" / "transitions.log");  // a fresh run: not appended to an old one
    dataset_log.emplace(run_dir_ / "feasibility" / "transitions.log", feasibility::TransitionLog::ReplayFn{},
                        datasetIdentity(run));
  }

  // The dataset and the estimators take each batch on a second thread (the
  // background worker), in order. Under CBTRL the actors mask with the estimators,
  // so each collect waits for them: their updates overlap the learner's on the same
  // batch. The other methods never read them while training, so the worker runs
  // ahead on its own. Either way a seeded run computes what it would one thing at a
  // time (feasibility.concurrent: false).
  std::optional<BackgroundWorker> worker;
  if (config_.feasibility.concurrent) worker.emplace();
  const bool masks_in_training = config_.method == Method::Cbtrl;
  auto dispatch = [&](std::function<void()> job) {
    if (worker)
      worker->submit(std::move(job));
    else
      job();
  };
  auto settle = [&] {
    if (worker) worker->wait();
  };
  struct Latest {  // the newest estimator update, written by the worker
    std::mutex mutex;
    std::optional<rl::FeasibilityStats> stats;
    std::uint64_t version = 0;
  } latest;

  // The estimators' state for a metrics row. Without masks they only serve "w. pc"
  // evaluations and the worker runs ahead: how far it has got is a matter of
  // timing, so it is not recorded.
  StageHooks hooks;
  hooks.before_estimators_read = settle;
  hooks.estimators = [&] {
    EstimatorReport r;
    if (!masks_in_training) return r;
    std::lock_guard lock(latest.mutex);
    r.version = latest.version;
    r.stats = latest.stats;
    return r;
  };

  long total_env_steps = 0;
  for (std::size_t si = 0; si < config_.stages.size(); ++si) {
    const StageConfig& stage = config_.stages[si];
    const auto stage_start = Clock::now();
    const std::vector<int> constrained = constrainedNodes(run, si);
    // Q_i is trained on all data so far before its controller starts (and masks).
    dispatch([&run, constrained, updates = config_.feasibility.pretrain_updates] {
      for (const int node : constrained) run.feasibility->train(node, updates);
    });
    if (masks_in_training) settle();

    const actors::ActorConfig ac = actorConfigFor(config_, si, stageSeed(config_.seed, si));
    actors::ActorLoop actor(run.make_env, *run.analysis, ac);
    if (masks_in_training)
      connectActor(actor, run);
    else
      connectPolicies(actor, run);

    {
      std::lock_guard lock(latest.mutex);
      latest.stats.reset();
      latest.version = 0;
    }
    StageLoop loop(run, recorder, si, hooks);
    long stage_env_steps = 0;
    const auto stopRequested = [&] { return stop_ && stop_->load(); };
    while (!loop.finished() && !stopRequested()) {
      auto batch = std::make_shared<const rl::TransitionBatch>(actor.collect(config_.rollout_steps));
      stage_env_steps += batch->size();
      dispatch([&, batch, constrained, si] {
        if (dataset_log) {
          dataset_log->append("trainer", static_cast<std::uint64_t>(dataset_log->records()), static_cast<std::uint32_t>(si),
                              *batch);
        }
        if (!run.feasibility) return;
        run.feasibility->add(*batch);
        for (const int node : constrained) {
          const rl::FeasibilityStats fs = run.feasibility->train(node, config_.feasibility.updates_per_collect);
          std::lock_guard lock(latest.mutex);
          latest.stats = fs;
          latest.version = run.feasibility->version(constrained.front());
        }
      });
      const learner::LearnerStats ls = loop.learn(*batch);
      if (masks_in_training) {
        settle();
        for (const int node : constrained)
          actor.setEstimator(node, &run.feasibility->estimator(node), run.feasibility->version(node));
      }
      actor.setPolicyVersion(loop.learner().version());

      const std::vector<actors::EpisodeRecord> finished = actor.takeFinishedEpisodes();
      recorder.recordViolations(si, total_env_steps + stage_env_steps, finished);
      loop.addEpisodes(EpisodeTotals::of(finished));
      loop.record(ls, total_env_steps + stage_env_steps);
      if (progress_) {
        const StageSummary& ss = loop.summary();
        Progress p;
        p.controller = stage.controller;
        p.controller_steps = ss.controller_steps;
        p.stage_steps = stage.steps;
        p.steps_per_second = static_cast<double>(total_env_steps + stage_env_steps) / std::max(1e-9, secondsSince(start));
        p.success_rate = loop.lastEvaluation();
        p.violations = ss.violations;
        const double done = std::min(1.0, static_cast<double>(ss.controller_steps) / static_cast<double>(stage.steps));
        const double elapsed = secondsSince(stage_start);
        p.eta_seconds = elapsed / std::max(1e-9, done) - elapsed;
        progress_(p);
      }
    }
    // Without masks nothing here reads the estimators: the worker goes on into the
    // next stage (its pretraining follows this stage's updates in its queue).
    if (masks_in_training) settle();
    // The episodes still running when the budget ran out: their violations happened in this stage too.
    const std::vector<actors::EpisodeRecord> cut = actor.takeUnfinishedEpisodes();
    recorder.recordViolations(si, total_env_steps + stage_env_steps, cut);
    loop.addEpisodes(EpisodeTotals::of(cut));
    const bool interrupted = !loop.finished();  // stopped by a request
    const long stopped_at = loop.summary().controller_steps;
    loop.end(stage_env_steps, !interrupted);
    total_env_steps += stage_env_steps;
    if (interrupted) {
      settle();
      const Interruption at{si, stageName(config_, si), stopped_at, stage.steps};
      writeInterruption(run_dir_, at);
      saveCheckpoints(run, run_dir_);
      TrainSummary summary;
      summary.wall_seconds = secondsSince(start);
      summary.env_steps = total_env_steps;
      summary.interrupted = at;
      return summary;
    }
    saveCheckpoints(run, run_dir_, masks_in_training);
  }
  settle();
  saveCheckpoints(run, run_dir_);
  if (progress_) {
    Progress p;
    p.final_evaluation_episodes = config_.final_eval_episodes;
    progress_(p);
  }
  try {
    return recorder.finish(run, total_env_steps, [this] { return stop_ && stop_->load(); });
  } catch (const actors::EpisodesStopped&) {
    TrainSummary summary;
    summary.wall_seconds = secondsSince(start);
    summary.env_steps = total_env_steps;
    summary.final_evaluation_stopped = true;
    return summary;
  }
}

}  // namespace cbtrl::training
