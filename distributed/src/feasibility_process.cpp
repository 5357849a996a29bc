// cbtrl-feasibility: the growing dataset (on disk, append-only) and the estimators.
#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <set>

#include "cbtrl/distributed/delivery_ledger.h"
#include "cbtrl/distributed/message_checks.h"
#include "cbtrl/distributed/network_exchange.h"
#include "cbtrl/distributed/process.h"
#include "cbtrl/distributed/run_end.h"
#include "cbtrl/distributed/trainer_restart_state.h"
#include "cbtrl/feasibility/transition_log.h"
#include "cbtrl/training/run_files.h"

namespace cbtrl::distributed {

namespace {
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
constexpr int kMaxUpdatesPerRound = 5000;  // stay responsive to control while catching up

// The trainer's DDS endpoints, made and dropped together (a rejoin makes them again).
struct TrainerEndpoints {
  transport::Participant participant;
  transport::TransitionSubscriber transitions;
  transport::WeightsPublisher weights_out;
  transport::WeightsSubscriber weights_in;  // for the learner's kept estimators (keep_best)
  transport::ControlSubscriber control_in;
  transport::StatsPublisher stats_out;
  transport::StatsSubscriber stats_in;
  explicit TrainerEndpoints(const transport::TransportOptions& options)
      : participant(options),
        transitions(participant),
        weights_out(participant),
        weights_in(participant),
        control_in(participant),
        stats_out(participant),
        stats_in(participant) {}
};

std::filesystem::path checkpointPath(const std::filesystem::path& dir, int node) {
  return dir / ("estimator_node" + std::to_string(node) + ".ckpt");
}
/// The update count and Adam's moments, so that training goes on as it was
/// (the discount's anneal follows the update count).
std::filesystem::path trainingStatePath(const std::filesystem::path& dir, int node) {
  return dir / ("estimator_node" + std::to_string(node) + ".training.ckpt");
}
}  // namespace

int runFeasibility(const ProcessOptions& o) {
  const training::TrainConfig config = loadProcessConfig(o);
  auto ctx = training::makeRunContext(config);
  training::RunContext& run = *ctx;
  if (!run.feasibility)
    throw std::runtime_error(config.source + ": method " + training::toString(config.method) + " has no feasibility estimators");
  feasibility::FeasibilityTrainer& trainer = *run.feasibility;
  const std::filesystem::path dir = std::filesystem::path(o.run_dir) / "feasibility";
  std::filesystem::create_directories(dir);

  DeliveryLedger ledger;
  BatchGate gate(shapeOf(run), "feasibility", std::cerr);
  // A restarted trainer reads back its dataset first; batches it already has are
  // duplicates. A record that does not fit the run (written by a build that did not
  // check) is skipped and reported, not the end of the restart.
  feasibility::TransitionLog log(
      dir / "transitions.log",
      [&](feasibility::LoggedBatch&& r) {
        if (!gate.admit(r.actor, r.sequence, r.stage, r.batch)) return;
        ledger.record(r.actor, r.sequence);
        trainer.add(r.batch);
      },
      training::datasetIdentity(run));
  if (log.records() > 0) {
    std::cout << "feasibility: " << log.records() << " batches read back from " << log.path().string()
              << (log.droppedTailBytes() ? " (a torn last record dropped)" : "") << std::endl;
  }

  // The prior dataset is another run's log: read, never appended to this one, so a
  // restart adds it once again from the same file.
  const training::PriorDataset prior = training::loadPriorDataset(run);
  if (!prior.path.empty()) {
    std::cout << "feasibility: prior dataset " << prior.path << ": " << prior.batches << " batches, " << prior.transitions
              << " transitions" << std::endl;
  }

  auto ep = std::make_unique<TrainerEndpoints>(transportOptions(o));
  auto joined = Clock::now();
  long malformed_control_before = 0;  // counted by endpoints dropped at a rejoin
  Rejections bad_weights("feasibility", std::cerr), bad_control("feasibility", std::cerr), bad_stats("feasibility", std::cerr);
  ActorRoster roster(shapeOf(run), bad_stats);
  std::cout << "feasibility: on DDS domain " << o.domain << (o.shared_memory ? "" : " (UDP only)")
            << "; waiting for the learner's run control" << std::endl;

  auto consume = [&](transport::ReceivedTransitions&& r) {
    if (r.batch.size() > 0) ledger.noteVersions(r.actor, r.batch.policy_version.back(), r.batch.estimator_version.back());
    log.append(r.actor, r.sequence, r.stage, r.batch);
    trainer.add(r.batch);
    ep->transitions.recycle(std::move(r.batch));
  };

  std::optional<transport::RunControl> control;
  long trained_stage = -1;
  std::vector<int> constrained;
  std::set<int> held;  // nodes whose kept estimator came back this stage: not trained further in it
  long owed_updates = 0;

  // A restart in the middle of a stage goes on from the checkpointed estimators
  // (at most a second old) instead of pretraining again, under new version numbers.
  const std::filesystem::path state_path = dir / "state.json";
  RestartState restart = readRestartState(state_path);
  bool republish = false;
  if (restart.stage >= 0 && log.records() > 0) {
    if (restart.stage >= static_cast<long>(config.stages.size())) {
      throw std::runtime_error(state_path.string() + ": stage " + std::to_string(restart.stage) + ", but the config has " +
                               std::to_string(config.stages.size()));
    }
    for (const auto& [node, version] : restart.versions) {
      if (!trainer.hasEstimator(node))
        throw std::runtime_error(state_path.string() + ": this run has no estimator for node " + std::to_string(node));
    }
    if (restart.checkpoint_stage == restart.stage) {
      trained_stage = restart.stage;
      constrained = training::constrainedNodes(run, static_cast<std::size_t>(trained_stage));
      held = restart.held;
      for (const int node : constrained) {
        const auto saved = training::loadNetworks(checkpointPath(dir, node));
        if (saved.size() != 1) throw std::runtime_error(checkpointPath(dir, node).string() + ": expected one network");
        trainer.load(node, saved.front());
        trainer.estimator(node).restoreTrainingState(training::loadNetworks(trainingStatePath(dir, node)));
        std::cout << "feasibility: restarted in stage " << trained_stage << ": Q for node " << node
                  << " from its checkpoint (version " << saved.front().version << ", " << trainer.estimator(node).updates()
                  << " updates)" << std::endl;
      }
      republish = true;
    } else {
      std::cout << "feasibility: restarted before stage " << restart.stage << " was checkpointed: pretraining it again"
                << std::endl;
    }
    // Whatever is trained next, published versions go on after the old ones.
    for (const auto& [node, version] : restart.versions) {
      trainer.continueVersionsAfter(node, version);
      std::cout << "feasibility: versions of Q for node " << node << " go on after " << trainer.version(node) << std::endl;
    }
  } else {
    std::filesystem::remove(state_path);  // another run's, or none
  }
  auto publish = [&](int node, std::uint32_t stage) {
    publishEstimator(ep->weights_out, trainer, node, stage);
    restart.stage = static_cast<long>(stage);
    restart.versions[node] = trainer.version(node);
    restart.held = held;
    writeRestartState(state_path, restart);
  };
  auto checkpoint = [&](std::uint32_t stage) {
    for (const int node : constrained) {
      training::saveNetworks(checkpointPath(dir, node), {trainer.snapshot(node)});
      training::saveNetworks(trainingStatePath(dir, node), trainer.estimator(node).trainingState());
    }
    restart.checkpoint_stage = static_cast<long>(stage);
    writeRestartState(state_path, restart);
  };
  transport::ProcessStats stats;
  stats.process = "feasibility";
  stats.run = o.run_id;
  auto last_sync = Clock::now();
  const auto started = Clock::now();
  const auto dataset_at_start = trainer.datasetSize();  // a restarted trainer's own rate counts its own arrivals
  while (!stopRequested()) {
    if (auto c = newestValidControl(ep->control_in.take(0ms), o.run_id, config, bad_control)) {
      if (!control) std::cout << "feasibility: run control received (stage " << c->stage << ")" << std::endl;
      control = std::move(c);
    }
    int fresh = 0;
    for (auto& r : ep->transitions.take(constrained.empty() ? 50ms : 0ms)) {
      // Checked before it is logged: a bad batch must never reach the append-only dataset.
      if (!gate.admit(r) || !ledger.record(r.actor, r.sequence)) continue;
      consume(std::move(r));
      ++fresh;
    }
    if (!control) {
      // Fast DDS 2.9 under DDS Security can leave a pair of endpoints unmatched for
      // good (docs/security.md): without the learner's control for rejoin_seconds,
      // join again as a new participant. Nothing is lost: batches not yet received
      // stay in the actors' writers (they wait for both consumers), those received
      // are logged, and the ledger refuses the ones delivered again.
      if (o.rejoin_seconds > 0 && Clock::now() - joined > std::chrono::seconds(o.rejoin_seconds)) {
        std::cerr << "feasibility: no run control for " << o.rejoin_seconds << " s; joining again as a new participant"
                  << std::endl;
        malformed_control_before += ep->control_in.malformed();
        ep.reset();
        ep = std::make_unique<TrainerEndpoints>(transportOptions(o));
        joined = Clock::now();
      }
      continue;
    }
    if (control->stop) break;
    if (republish && static_cast<long>(control->stage) == trained_stage) {
      // The actors wait for a newer estimator than theirs before they collect again.
      for (const int node : constrained) {
        trainer.loadAsNextVersion(node, trainer.snapshot(node));
        publish(node, control->stage);
        std::cout << "feasibility: stage " << control->stage << ": Q for node " << node << " published again as version "
                  << trainer.version(node) << std::endl;
      }
      republish = false;
    }
    if (static_cast<long>(control->stage) != trained_stage) {
      republish = false;
      // Q_i is trained on all data so far before its controller starts; actors wait for it.
      trained_stage = control->stage;
      constrained = training::constrainedNodes(run, control->stage);
      for (const int node : constrained) {
        const auto fs = trainer.train(node, config.feasibility.pretrain_updates);
        publish(node, control->stage);
        std::cout << "feasibility: stage " << control->stage << ": Q for node " << node << " pretrained on "
                  << trainer.datasetSize() << " transitions (" << fs.updates << " updates, loss " << fs.loss << ")" << std::endl;
      }
      checkpoint(control->stage);
      owed_updates = 0;
      fresh = 0;
      held.clear();
    }
    // keep_best: the learner sends back the estimator that masked the stage's best
    // policy; it becomes this node's next version, and the last one of the stage.
    for (const auto& w : ep->weights_in.take(0ms)) {
      const std::optional<int> node = keptEstimatorNode(w);
      if (!node || w.stage != control->stage || held.count(*node)) continue;
      if (!trainer.hasEstimator(*node)) {
        bad_weights.add(w.owner, "a kept estimator", "this run has no estimator for node " + std::to_string(*node));
        continue;
      }
      std::uint64_t version = 0;
      try {  // the estimator refuses a wrong shape or a value that is not finite, unchanged
        version = trainer.loadAsNextVersion(*node, w.snapshot);
      } catch (const nn::SnapshotError& e) {
        bad_weights.add(w.owner, "a kept estimator", e.what());
        continue;
      }
      held.insert(*node);
      publish(*node, control->stage);
      checkpoint(control->stage);  // a restart must come back with the kept values, which the learner waits for
      std::cout << "feasibility: stage " << control->stage << ": Q for node " << *node
                << " set back to the one that masked the best policy (version " << version << ")" << std::endl;
    }
    // The single-process ratio: updates_per_collect updates per batch of new data.
    if (!constrained.empty()) owed_updates += static_cast<long>(fresh) * config.feasibility.updates_per_collect;
    if (!constrained.empty() && owed_updates > 0) {
      const int updates = static_cast<int>(std::min<long>(owed_updates, kMaxUpdatesPerRound));
      for (const int node : constrained) {
        if (held.count(node)) continue;
        trainer.train(node, updates);
        publish(node, control->stage);
      }
      owed_updates -= updates;
    }
    if (Clock::now() - last_sync > 1s) {
      log.sync();
      if (!constrained.empty()) checkpoint(control->stage);
      stats.stage = control->stage;
      stats.env_steps = static_cast<std::uint64_t>(trainer.datasetSize());
      stats.estimator_version = constrained.empty() ? 0 : trainer.version(constrained.front());
      stats.steps_per_second = static_cast<double>(trainer.datasetSize() - dataset_at_start) /
                               std::max(1e-9, std::chrono::duration<double>(Clock::now() - started).count());
      stats.queue_depth = static_cast<std::uint64_t>(std::max<long>(0, owed_updates));
      ep->stats_out.publish(stats);
      last_sync = Clock::now();
    }
  }
  const std::string missing = drainActors(ep->transitions, ep->stats_in, gate, ledger, roster, o.actors, consume, drainLimit());
  log.sync();
  for (const int node : trainer.constraints()) training::saveNetworks(checkpointPath(dir, node), {trainer.snapshot(node)});
  writeDeliveryReport(o.run_dir, "feasibility", missing, ledger,
                      {{"dataset_transitions", trainer.datasetSize()},
                       {"log_records", log.records()},
                       {"rejected_batches", gate.rejected()},
                       {"rejected", gate.toJson()},
                       {"rejected_messages", rejectedMessages(bad_weights, &bad_control, &bad_stats,
                                                              malformed_control_before + ep->control_in.malformed())},
                       {"superseded", roster.supersededJson(ledger)}});
  stats.finished = true;
  ep->stats_out.publish(stats);
  if (stopRequested()) return 130;
  if (!missing.empty()) throw std::runtime_error("the run ended with transitions missing: " + missing);
  return 0;
}

}  // namespace cbtrl::distributed
