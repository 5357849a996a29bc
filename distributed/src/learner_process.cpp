// cbtrl-learner: the run's coordinator. Runs the stages in order, trains the
// stage's controller on the actors' transitions, publishes its versions, and
// writes the same run directory as the single-process `cbtrl train`.
#include <algorithm>
#include <chrono>
#include <deque>
#include <iostream>
#include <optional>
#include <set>

#include "cbtrl/distributed/delivery_ledger.h"
#include "cbtrl/distributed/network_exchange.h"
#include "cbtrl/distributed/process.h"
#include "cbtrl/distributed/run_end.h"
#include "cbtrl/training/run_progress.h"
#include "cbtrl/training/run_recorder.h"
#include "cbtrl/training/stage_loop.h"
#include "cbtrl/training/trainer.h"

namespace cbtrl::distributed {

namespace {
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// A restarted learner's policy versions begin at incarnation * this, above any its
// predecessors made, so that the actors adopt them (they take only newer versions)
// and PPO drops every batch acted with a predecessor's policy as stale.
constexpr std::uint64_t kVersionsPerIncarnation = 1'000'000'000;

transport::RunControl controlFor(const training::RunContext& run, const std::string& run_id, std::uint32_t stage,
                                 int incarnation) {
  transport::RunControl c;
  c.run = run_id;
  c.learner_incarnation = static_cast<std::uint32_t>(incarnation);
  c.stage = stage;
  c.learning_controller = run.config.stages.at(stage).controller;
  for (const auto& [id, l] : run.learners) c.policy_versions.emplace_back(id, l->version());
  return c;
}

// A restart goes on after the last stage its predecessors finished: their
// summaries and checkpoints (policies, and the estimators as they then were), and
// versions above theirs. Returns where to go on from.
training::RunProgress resumeRun(training::RunContext& run, const ProcessOptions& o) {
  std::optional<training::RunProgress> done = training::readRunProgress(o.run_dir, run.config);
  if (done && done->stages_done > 0) training::loadCheckpoints(run, o.run_dir);
  const std::uint64_t first_version = static_cast<std::uint64_t>(o.incarnation) * kVersionsPerIncarnation;
  for (auto& [id, l] : run.learners) {
    std::vector<nn::ParameterSnapshot> snapshots = l->snapshots();
    for (auto& s : snapshots) s.version = first_version + s.version % kVersionsPerIncarnation;
    l->load(snapshots);
  }
  training::RunProgress from = done.value_or(training::RunProgress{});
  std::cout << "learner: restart " << o.incarnation << " of this run: going on from stage " << from.stages_done
            << (from.stages_done > 0 ? " with the checkpoints of the stages before it" : " (no stage had finished)")
            << "; policy versions from " << first_version << std::endl;
  return from;
}
}  // namespace

int runLearner(const ProcessOptions& o) {
  const training::TrainConfig config = loadProcessConfig(o);
  auto ctx = training::makeRunContext(config);
  training::RunContext& run = *ctx;
  const std::optional<training::RunProgress> resumed =
      o.incarnation > 0 ? std::optional<training::RunProgress>(resumeRun(run, o)) : std::nullopt;
  training::RunRecorder recorder(run.config, o.run_dir, run.spec.observation_names, resumed ? &*resumed : nullptr);

  transport::Participant participant(transportOptions(o));
  transport::TransitionSubscriber transitions(participant);
  transport::WeightsPublisher weights_out(participant);
  transport::WeightsSubscriber weights_in(participant);
  transport::ControlPublisher control_out(participant);
  transport::StatsPublisher stats_out(participant);
  transport::StatsSubscriber stats_in(participant);
  Rejections bad_weights("learner", std::cerr), bad_stats("learner", std::cerr);
  NetworkInbox estimators(run, {.controllers = false, .estimators = true}, bad_weights);
  // A restarted learner misses what its predecessor received; the feasibility
  // trainer's log is where every batch is kept exactly once.
  DeliveryLedger ledger = resumed ? DeliveryLedger::joiningLate() : DeliveryLedger{};
  BatchGate gate(shapeOf(run), "learner", std::cerr);
  ActorRoster roster(shapeOf(run), bad_stats);

  for (const auto& [id, l] : run.learners) publishController(weights_out, *l, 0);
  transport::ProcessStats stats;
  stats.process = "learner";
  stats.run = o.run_id;
  long total_env_steps = resumed ? resumed->env_steps : 0;
  long stale_stage_batches = resumed ? resumed->batches_from_an_earlier_stage : 0;
  auto last_stats = Clock::now() - 1s;

  std::deque<transport::ReceivedTransitions> received;  // taken, not yet learned from (kept across stages)
  // keep_best: the estimators that masked the best policy go back through the
  // feasibility trainer, the one writer of estimator versions. The stage ends once
  // this process holds them again as a version newer than the kept one (the
  // trainer's adoption, after which it trains the node no further in the stage), so
  // that the next stage's actors and the final evaluation mask with them.
  auto handBackKeptEstimators = [&](const training::BestPolicy& kept, std::uint32_t stage) {
    for (const auto& [node, snapshot] : kept.estimators()) publishKeptEstimator(weights_out, node, snapshot, stage);
    const auto deadline = Clock::now() + 60s;
    for (;;) {
      bool all_back = true;
      for (const auto& [node, snapshot] : kept.estimators()) {
        all_back = all_back && run.feasibility->version(node) > snapshot.version &&
                   run.feasibility->snapshot(node).values == snapshot.values;
      }
      if (all_back || stopRequested()) return;
      if (Clock::now() > deadline) {
        throw std::runtime_error("stage " + std::to_string(stage) +
                                 ": the feasibility trainer did not publish the kept estimators within 60 s");
      }
      for (const auto& w : weights_in.take(20ms)) estimators.apply(w);
      roster.update(stats_in, 0ms);
      for (auto& r : transitions.take(0ms)) {  // keep the actors' writers flowing meanwhile
        if (gate.admit(r) && ledger.record(r.actor, r.sequence)) received.push_back(std::move(r));
      }
    }
  };
  // The learner's status on the statistics topic, with the stage's control again.
  auto publishStats = [&](training::StageLoop& loop, std::size_t stage_index, const transport::RunControl& stage_control) {
    const training::StageSummary& ss = loop.summary();
    stats.stage = static_cast<std::uint32_t>(stage_index);
    stats.env_steps = static_cast<std::uint64_t>(total_env_steps);
    stats.controller_steps = static_cast<std::uint64_t>(ss.controller_steps);
    stats.stage_steps = static_cast<std::uint64_t>(config.stages[stage_index].steps);
    stats.policy_version = loop.learner().version();
    stats.estimator_version = loop.constrained().empty() ? 0 : run.feasibility->version(loop.constrained().front());
    stats.eval_success = loop.lastEvaluation();
    stats.violations = static_cast<std::uint64_t>(ss.violations);
    stats.steps_per_second = static_cast<double>(total_env_steps) / std::max(1e-9, recorder.elapsedSeconds());
    stats.queue_depth = received.size();
    stats_out.publish(stats);
    control_out.publish(stage_control);
    last_stats = Clock::now();
  };
  // A predecessor's batch given again from the actors' history: in the totals already.
  auto countedBefore = [&](const transport::ReceivedTransitions& r) {
    if (!resumed) return false;
    const auto it = resumed->batches_counted.find(r.actor);
    return it != resumed->batches_counted.end() && r.sequence < it->second;
  };
  std::size_t si = resumed ? resumed->stages_done : 0;
  training::StageHooks hooks;
  hooks.restore_kept = [&](const training::BestPolicy& kept, learner::ControllerLearner& learner) {
    if (stopRequested() || !kept.restorePolicy(learner)) return false;
    handBackKeptEstimators(kept, static_cast<std::uint32_t>(si));
    return true;
  };
  std::optional<training::Interruption> interrupted;  // a stage stopped by a signal before its end
  for (; si < config.stages.size() && !stopRequested(); ++si) {
    const training::StageConfig& stage = config.stages[si];
    // Published again with the statistics: the control topic has one instance for
    // every writer, so a reader that missed it (or had it displaced) hears it again.
    const transport::RunControl stage_control = controlFor(run, o.run_id, static_cast<std::uint32_t>(si), o.incarnation);
    control_out.publish(stage_control);
    std::cout << "learner: stage " << si << " (" << stage.controller << ", " << stage.steps << " steps)" << std::endl;
    training::StageLoop loop(run, recorder, si, hooks);
    learner::ControllerLearner& learner = loop.learner();
    long stage_env_steps = 0;
    training::EpisodeTotals reported;  // the actors' totals of this stage at the last row
    auto last_arrival = Clock::now();  // for the stall limit
    while (!loop.finished() && !stopRequested()) {
      for (const auto& w : weights_in.take(0ms)) estimators.apply(w);
      roster.update(stats_in, 0ms);
      if (received.empty()) {
        for (auto& r : transitions.take(50ms)) {
          if (!gate.admit(r)) continue;  // dropped and counted: it neither counts as an arrival nor is learned from
          last_arrival = Clock::now();
          if (ledger.record(r.actor, r.sequence)) received.push_back(std::move(r));  // a duplicate is never learned from twice
        }
        if (o.stall_seconds > 0 && Clock::now() - last_arrival > std::chrono::seconds(o.stall_seconds)) {
          throw std::runtime_error("stage " + std::to_string(si) + " (" + stage.controller + ") received no transitions for " +
                                   std::to_string(o.stall_seconds) + " s at " + std::to_string(loop.summary().controller_steps) +
                                   " of " + std::to_string(stage.steps) +
                                   " steps; the actors last reported: " + roster.describe());
        }
      }
      while (!received.empty() && !loop.finished()) {
        transport::ReceivedTransitions r = std::move(received.front());
        received.pop_front();
        const rl::TransitionBatch& batch = r.batch;
        const bool counted_before = countedBefore(r);
        if (!counted_before) total_env_steps += batch.size();
        if (batch.size() > 0) ledger.noteVersions(r.actor, batch.policy_version.back(), batch.estimator_version.back());
        if (r.stage == si) {
          stage_env_steps += batch.size();
          const learner::LearnerStats ls = loop.learn(batch);
          if (ls.updated) publishController(weights_out, learner, static_cast<std::uint32_t>(si));
          // Episodes and violations of this stage, as the actors last reported them.
          const training::EpisodeTotals now = roster.stageTotals(si);
          training::EpisodeTotals since = now - reported;
          if (since.episodes < 0) since = {};  // an actor restarted: its counts began again
          reported = now;
          loop.addEpisodes(since);
          loop.record(ls, total_env_steps);
        } else if (!counted_before) {
          ++stale_stage_batches;  // collected before the actor saw this stage: kept by the feasibility trainer only
        }
        transitions.recycle(std::move(r.batch));
      }
      if (Clock::now() - last_stats > 500ms) publishStats(loop, si, stage_control);
    }
    if (stopRequested() && !loop.finished())
      interrupted = training::Interruption{si, training::stageName(config, si), loop.summary().controller_steps, stage.steps};
    loop.end(stage_env_steps, !interrupted);
    publishStats(loop, si, stage_control);  // a stage shorter than the interval is still reported at its end
    publishController(weights_out, learner, static_cast<std::uint32_t>(si));
    // A stopped stage's partial policy is saved as well, and said to be so.
    if (interrupted) training::writeInterruption(o.run_dir, *interrupted);
    training::saveCheckpoints(run, o.run_dir);
    if (interrupted) break;
    training::writeRunProgress(o.run_dir, recorder.progress(si + 1, total_env_steps, stale_stage_batches, ledger.contiguous()));
  }

  transport::RunControl stop =
      controlFor(run, o.run_id, static_cast<std::uint32_t>(std::min(si, config.stages.size() - 1)), o.incarnation);
  stop.stop = true;
  control_out.publish(stop);
  const std::string missing = drainActors(
      transitions, stats_in, gate, ledger, roster, o.actors,
      [&](transport::ReceivedTransitions&& r) { total_env_steps += r.batch.size(); }, drainLimit());
  for (const auto& r : received) total_env_steps += r.batch.size();
  for (const auto& w : weights_in.take(0ms)) estimators.apply(w);
  writeDeliveryReport(o.run_dir, "learner", missing, ledger,
                      {{"batches_from_an_earlier_stage", stale_stage_batches},
                       {"rejected_batches", gate.rejected()},
                       {"rejected", gate.toJson()},
                       {"rejected_messages", rejectedMessages(bad_weights, nullptr, &bad_stats, 0)},
                       {"superseded", roster.supersededJson(ledger)}});
  // The finished stages' violations as the actors last reported them, into the
  // progress a resumed run starts from: its actors will be new, and the count the
  // learner saw when each stage ended lags the actors' (statistics every 500 ms,
  // collection beyond the budget).
  auto keepReportedViolations = [&] {
    if (std::optional<training::RunProgress> progress = training::readRunProgress(o.run_dir, run.config)) {
      for (std::size_t s = 0; s < progress->stages.size(); ++s)
        progress->stages[s].violations = std::max(progress->stages[s].violations, roster.stageViolations(s));
      training::writeRunProgress(o.run_dir, *progress);
    }
  };
  if (stopRequested()) {
    keepReportedViolations();
    if (interrupted) {
      std::cerr << "learner: stopped by a signal in " << interrupted->describe()
                << "; its checkpoints hold that stage's partial policy (interrupted.json), no final evaluation" << std::endl;
    } else {
      std::cerr << "learner: stopped by a signal after stage " << si
                << "; checkpoints of the finished stages kept, no final evaluation" << std::endl;
    }
    return 130;
  }
  if (!missing.empty()) throw std::runtime_error("the run ended with transitions missing: " + missing);
  training::saveCheckpoints(run, o.run_dir);  // with the newest estimators received
  // Each stage's violations from the actors' final statistics: the counts seen while
  // a stage ran lag the actors (statistics come every 500 ms) and miss what they
  // collected beyond the budget, which the environment still went through.
  for (std::size_t s = 0; s < si; ++s) recorder.raiseStageViolations(s, roster.stageViolations(s));
  training::TrainSummary summary;
  try {
    summary = recorder.finish(run, total_env_steps, [] { return stopRequested(); });
  } catch (const actors::EpisodesStopped&) {
    keepReportedViolations();
    std::cerr << "learner: stopped by a signal in the final evaluation; every stage is done and saved, and "
                 "cbtrl launch --resume evaluates it"
              << std::endl;
    return 130;
  }
  stats.finished = true;
  stats.eval_success = summary.final_eval.success_rate;
  stats_out.publish(stats);
  std::cout << "learner: done; final evaluation success " << summary.final_eval.success_rate << " over "
            << summary.final_eval.episodes << " episodes" << std::endl;
  return 0;
}

}  // namespace cbtrl::distributed
