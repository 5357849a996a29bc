// cbtrl-feasibility: the growing dataset (on disk, append-only) and the estimators.
#include <chrono>
#include <iostream>
#include <optional>
#include <set>

#include "cbtrl/distributed/delivery_ledger.h"
#include "cbtrl/distributed/network_exchange.h"
#include "cbtrl/distributed/process.h"
#include "cbtrl/distributed/run_end.h"
#include "cbtrl/feasibility/transition_log.h"
#include "cbtrl/training/run_files.h"

namespace cbtrl::distributed {

namespace {
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
constexpr int kMaxUpdatesPerRound = 5000;  // stay responsive to control while catching up
}  // namespace

int runFeasibility(const ProcessOptions& o) {
  const training::TrainConfig config = loadProcessConfig(o);
  auto ctx = training::makeRunContext(config);
  training::RunContext& run = *ctx;
  if (!run.feasibility) throw std::runtime_error(config.source + ": method " + training::toString(config.method) + " has no feasibility estimators");
  feasibility::FeasibilityTrainer& trainer = *run.feasibility;
  const std::filesystem::path dir = std::filesystem::path(o.run_dir) / "feasibility";
  std::filesystem::create_directories(dir);

  DeliveryLedger ledger;
  // A restarted trainer reads back its dataset first; batches it already has are duplicates.
  feasibility::TransitionLog log(dir / "transitions.log", [&](feasibility::LoggedBatch&& r) {
    ledger.record(r.actor, r.sequence);
    trainer.add(r.batch);
  });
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

  transport::Participant participant(transportOptions(o));
  transport::TransitionSubscriber transitions(participant);
  transport::WeightsPublisher weights_out(participant);
  transport::WeightsSubscriber weights_in(participant);  // for the learner's kept estimators (keep_best)
  transport::ControlSubscriber control_in(participant);
  transport::StatsPublisher stats_out(participant);
  transport::StatsSubscriber stats_in(participant);
  ActorRoster roster;

  auto consume = [&](transport::ReceivedTransitions&& r) {
    if (r.batch.size() > 0) ledger.noteVersions(r.actor, r.batch.policy_version.back(), r.batch.estimator_version.back());
    log.append({r.actor, r.sequence, r.stage, r.batch});
    trainer.add(r.batch);
  };

  std::optional<transport::RunControl> control;
  long trained_stage = -1;
  std::vector<int> constrained;
  std::set<int> held;  // nodes whose kept estimator came back this stage: not trained further in it
  long owed_updates = 0;
  transport::ProcessStats stats;
  stats.process = "feasibility";
  stats.run = o.run_id;
  auto last_sync = Clock::now();
  while (!stopRequested()) {
    if (auto c = control_in.take(0ms); c && c->run == o.run_id) control = std::move(c);
    int fresh = 0;
    for (auto& r : transitions.take(constrained.empty() ? 50ms : 0ms)) {
      if (!ledger.record(r.actor, r.sequence)) continue;
      consume(std::move(r));
      ++fresh;
    }
    if (!control) continue;
    if (control->stop) break;
    if (static_cast<long>(control->stage) != trained_stage) {
      // Q_i is trained on all data so far before its controller starts; actors wait for it.
      trained_stage = control->stage;
      constrained = training::constrainedNodes(run, control->learning_controller);
      for (const int node : constrained) {
        const auto fs = trainer.train(node, config.feasibility.pretrain_updates);
        publishEstimator(weights_out, trainer, node, control->stage);
        std::cout << "feasibility: stage " << control->stage << ": Q for node " << node << " pretrained on "
                  << trainer.datasetSize() << " transitions (" << fs.updates << " updates, loss " << fs.loss << ")" << std::endl;
      }
      owed_updates = 0;
      fresh = 0;
      held.clear();
    }
    // keep_best: the learner sends back the estimator that masked the stage's best
    // policy; it becomes this node's next version, and the last one of the stage.
    for (const auto& w : weights_in.take(0ms)) {
      const std::optional<int> node = keptEstimatorNode(w);
      if (!node || w.stage != control->stage || held.count(*node)) continue;
      if (!trainer.hasEstimator(*node)) {
        throw std::runtime_error("the learner kept an estimator for node " + std::to_string(*node) + ", which this run does not have");
      }
      const std::uint64_t version = trainer.loadAsNextVersion(*node, w.snapshot);
      publishEstimator(weights_out, trainer, *node, control->stage);
      held.insert(*node);
      std::cout << "feasibility: stage " << control->stage << ": Q for node " << *node
                << " set back to the one that masked the best policy (version " << version << ")" << std::endl;
    }
    // The single-process ratio: updates_per_collect updates per batch of new data.
    owed_updates += static_cast<long>(fresh) * config.feasibility.updates_per_collect;
    if (!constrained.empty() && owed_updates > 0) {
      const int updates = static_cast<int>(std::min<long>(owed_updates, kMaxUpdatesPerRound));
      for (const int node : constrained) {
        if (held.count(node)) continue;
        trainer.train(node, updates);
        publishEstimator(weights_out, trainer, node, control->stage);
      }
      owed_updates -= updates;
    }
    if (Clock::now() - last_sync > 1s) {
      log.sync();
      stats.stage = control->stage;
      stats.env_steps = static_cast<std::uint64_t>(trainer.datasetSize());
      stats.estimator_version = constrained.empty() ? 0 : trainer.version(constrained.front());
      stats_out.publish(stats);
      last_sync = Clock::now();
    }
  }
  const std::string missing = drainActors(transitions, stats_in, ledger, roster, o.actors, consume, drainLimit());
  log.sync();
  for (const int node : trainer.constraints()) {
    training::saveNetworks(dir / ("estimator_node" + std::to_string(node) + ".ckpt"), {trainer.snapshot(node)});
  }
  writeDeliveryReport(o.run_dir, "feasibility", missing, ledger,
                      {{"dataset_transitions", trainer.datasetSize()}, {"log_records", log.records()}});
  stats.finished = true;
  stats_out.publish(stats);
  if (stopRequested()) return 130;
  if (!missing.empty()) throw std::runtime_error("the run ended with transitions missing: " + missing);
  return 0;
}

}  // namespace cbtrl::distributed
