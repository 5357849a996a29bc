// cbtrl-actor: environments under the tree, acting with the newest networks received.
#include <chrono>
#include <iostream>
#include <memory>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "cbtrl/distributed/message_checks.h"
#include "cbtrl/distributed/network_exchange.h"
#include "cbtrl/distributed/process.h"
#include "cbtrl/distributed/run_end.h"
#include "cbtrl/learner/algorithms.h"
#include "cbtrl/training/run_files.h"
#include "cbtrl/training/run_recorder.h"
#include "cbtrl/training/violation_log.h"

namespace cbtrl::distributed {

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// Why this actor cannot collect in the control's stage yet, or "" once it can:
// the required policy versions are loaded and, under progress constraints, the
// learning controller's estimators have been trained for this stage (so that no
// step is taken unmasked).
std::string notReadyFor(const transport::RunControl& control, const training::RunContext& run, const NetworkInbox& inbox) {
  for (const auto& [controller, version] : control.policy_versions) {
    if (!inbox.hasPolicy(controller, version))
      return "no version " + std::to_string(version) + " of policy " + controller + " yet";
  }
  if (run.config.method == training::Method::Cbtrl && run.learners.count(control.learning_controller)) {
    for (const int node : training::constrainedNodes(run, control.stage)) {
      if (inbox.estimatorStage(node) < static_cast<long>(control.stage)) {
        return "no estimator of node " + std::to_string(node) + " trained for stage " + std::to_string(control.stage) + " yet";
      }
    }
  }
  return {};
}

// The actor's DDS endpoints, made and dropped together: an actor that rejoins
// makes them again as a new participant.
struct ActorEndpoints {
  transport::Participant participant;
  transport::TransitionPublisher transitions;
  transport::WeightsSubscriber weights_in;
  transport::ControlSubscriber control_in;
  transport::StatsPublisher stats_out;
  ActorEndpoints(const transport::TransportOptions& options, const std::string& id, std::uint64_t first_sequence)
      : participant(options),
        transitions(participant, id, first_sequence),
        weights_in(participant),
        control_in(participant),
        stats_out(participant) {}

  /// What of the run's other processes these endpoints have not matched, or "":
  /// `consumers` readers of the transitions and writers of networks (the learner
  /// and, under progress constraints, the feasibility trainer), and the learner's control.
  std::string missingPeers(int consumers) const {
    const std::string of = " of " + std::to_string(consumers);
    if (const int n = transitions.matchedReaders(); n < consumers) return std::to_string(n) + of + " readers of its transitions";
    if (const int n = weights_in.matchedWriters(); n < consumers) return std::to_string(n) + of + " writers of networks";
    if (control_in.matchedWriters() < 1) return "no writer of run control";
    return {};
  }
};

}  // namespace

int runActor(const ProcessOptions& o) {
  const training::TrainConfig config = loadProcessConfig(o);
  auto ctx = training::makeRunContext(config);
  training::RunContext& run = *ctx;

  auto endpoints = std::make_unique<ActorEndpoints>(transportOptions(o), o.id, 0);
  auto peers_complete = Clock::now();  // the last time every peer was matched, or when these endpoints were made
  long rejoins = 0;
  long malformed_control_before = 0;  // counted by endpoints this actor has dropped
  Rejections bad_weights(o.id, std::cerr), bad_control(o.id, std::cerr);
  NetworkInbox inbox(run, {}, bad_weights);

  std::optional<transport::RunControl> control;
  std::unique_ptr<actors::ActorLoop> actor;
  std::uint32_t acting_stage = 0;
  std::uint32_t learner_incarnation = 0;  // of the learner whose control this actor follows
  transport::ProcessStats stats;
  stats.process = o.id;
  stats.run = o.run_id;
  stats.supersedes = o.supersedes;
  if (!o.supersedes.empty() && o.supersedes == o.id)
    throw std::runtime_error("--supersedes " + o.supersedes + ": an actor cannot replace itself");
  const auto start = Clock::now();
  auto last_stats = Clock::now() - 1s;
  std::set<std::uint64_t> policy_versions_used;
  // This actor's violations, one row each; the launcher merges every actor's file into RUN/violations.csv.
  training::ViolationLog violation_log(std::filesystem::path(o.run_dir) / "actors" / (o.id + "_violations.csv"),
                                       run.spec.observation_names, o.id);
  // Pacing keeps the single-process ratio of learning to data. PPO is on-policy:
  // per policy version an actor collects its share of one batch, then waits, so
  // the learner never receives data older than its policy lag. DQN makes a version
  // per batch it consumes, so versions count consumed batches: with N actors, an
  // actor sends its k-th batch of the stage once N*k <= consumed + N - 1, which
  // keeps at most about one batch per actor in flight.
  const bool per_batch = !learner::algorithm(config.algorithm).on_policy;
  const long actors_n = std::max(1, o.actors);
  const long share =
      per_batch ? 0 : (config.algorithm_settings.of(config.algorithm).transitionsPerUpdate() + actors_n - 1) / actors_n;
  std::uint64_t stage_start_version = 0;
  long batches_in_stage = 0;
  std::uint64_t counted_version = ~std::uint64_t{0};
  long learning_steps_at_version = 0;
  long own_steps_in_stage = 0;  // of the learning controller, this actor, this stage
  // The estimators keep the single-process ratio of updates to data: an actor
  // sends at most kBatchesPerEstimatorVersion batches, then waits for a newer
  // estimator (trained on them) before it collects again.
  constexpr int kBatchesPerEstimatorVersion = 2;
  std::uint64_t estimator_versions_seen = ~std::uint64_t{0};
  int batches_at_estimator_version = 0;
  std::vector<int> constrained;
  const int consumers = run.feasibility ? 2 : 1;  // the learner and the feasibility trainer

  auto publishStats = [&](bool finished) {
    stats.batches_published = endpoints->transitions.published();
    stats.steps_per_second =
        static_cast<double>(stats.env_steps) / std::max(1e-9, std::chrono::duration<double>(Clock::now() - start).count());
    stats.finished = finished;
    endpoints->stats_out.publish(stats);
    last_stats = Clock::now();
  };
  auto countEpisodes = [&](const std::vector<actors::EpisodeRecord>& episodes) {
    violation_log.record(acting_stage, training::stageName(config, acting_stage), static_cast<long>(stats.env_steps), episodes);
    const training::EpisodeTotals totals = training::EpisodeTotals::of(episodes);
    stats.episodes += static_cast<std::uint64_t>(totals.episodes);
    stats.successes += static_cast<std::uint64_t>(totals.successes);
    stats.violations += static_cast<std::uint64_t>(totals.violations);
    stats.violations_by_stage.resize(std::max<std::size_t>(stats.violations_by_stage.size(), acting_stage + 1), 0);
    stats.violations_by_stage[acting_stage] += static_cast<std::uint64_t>(totals.violations);
    stats.mask_fallbacks += static_cast<std::uint64_t>(totals.mask_fallbacks);
    stats.episode_return_sum += totals.return_sum;
  };

  // A wait is logged every 10 s it lasts, with its reason: a run that stalls says
  // which actor waits for what (a consumer not matched, a version not received).
  auto last_collected = Clock::now(), last_wait_note = Clock::now();
  auto wait = [&](const std::string& why, std::chrono::milliseconds pause) {
    const auto now = Clock::now();
    if (now - last_collected > 10s && now - last_wait_note > 10s) {
      std::cerr << o.id << ": nothing collected for "
                << std::chrono::duration_cast<std::chrono::seconds>(now - last_collected).count() << " s: " << why << std::endl;
      last_wait_note = now;
    }
    std::this_thread::sleep_for(pause);
  };
  // Fast DDS 2.9 under DDS Security can leave a pair of endpoints unmatched for
  // good (docs/security.md). A peer missing for rejoin_seconds makes the actor join
  // again as a new participant, authenticated and matched afresh; once it has
  // published, only while both consumers read its transitions (a restarting
  // consumer needs the old writer's history) and after they acknowledged them.
  // Checked four times a second, not at every pass of the loop: three DDS status
  // queries each, where a pacing wait passes every millisecond.
  auto last_peer_check = Clock::now() - 1s;
  auto rejoinIfPeersMissing = [&] {
    if (Clock::now() - last_peer_check < 250ms) return;
    last_peer_check = Clock::now();
    const std::string missing = endpoints->missingPeers(consumers);
    if (missing.empty()) peers_complete = Clock::now();
    if (missing.empty() || o.rejoin_seconds <= 0 || Clock::now() - peers_complete < std::chrono::seconds(o.rejoin_seconds))
      return;
    if (endpoints->transitions.published() > 0) {
      if (endpoints->transitions.matchedReaders() < consumers) return;
      if (!endpoints->transitions.waitForAcknowledgments(5s)) {
        peers_complete = Clock::now();  // try again later, not at every step
        return;
      }
    }
    std::cerr << o.id << ": " << missing << " for " << o.rejoin_seconds << " s; joining again as a new participant" << std::endl;
    const std::uint64_t next_sequence = endpoints->transitions.published();
    malformed_control_before += endpoints->control_in.malformed();
    endpoints.reset();  // the old participant leaves before the new one is announced
    endpoints = std::make_unique<ActorEndpoints>(transportOptions(o), o.id, next_sequence);
    peers_complete = Clock::now();
    ++rejoins;
  };
  while (!stopRequested()) {
    if (auto c = newestValidControl(endpoints->control_in.take(actor ? 0ms : 50ms), o.run_id, config, bad_control))
      control = std::move(c);
    for (const auto& w : endpoints->weights_in.take(0ms)) inbox.apply(w);
    rejoinIfPeersMissing();
    if (Clock::now() - last_stats > 500ms) publishStats(false);
    if (!control) {
      wait("no run control from the learner", 0ms);
      continue;
    }
    if (control->stop) break;
    // The transitions topic keeps only each writer's newest 64 batches for late
    // readers (transient-local): a consumer matched after more than that would miss
    // the first ones. Start only when the learner and the trainer are there.
    if (const int matched = endpoints->transitions.matchedReaders(); matched < consumers) {
      wait("the transitions have " + std::to_string(matched) + " of " + std::to_string(consumers) + " readers (the learner" +
               (consumers > 1 ? " and the feasibility trainer)" : ")"),
           5ms);
      continue;
    }
    if (const std::string why = notReadyFor(*control, run, inbox); !why.empty()) {
      wait(why, 5ms);
      continue;
    }
    // A restarted learner begins its stage again: so does the actor, with its pacing.
    if (!actor || acting_stage != control->stage || learner_incarnation != control->learner_incarnation) {
      if (actor) countEpisodes(actor->takeUnfinishedEpisodes());  // the old stage's episodes, cut where they stand
      if (actor && learner_incarnation != control->learner_incarnation) {
        std::cout << o.id << ": the learner restarted (incarnation " << control->learner_incarnation << "): stage "
                  << control->stage << " begins again" << std::endl;
      }
      learner_incarnation = control->learner_incarnation;
      acting_stage = control->stage;
      counted_version = ~std::uint64_t{0};
      own_steps_in_stage = 0;
      batches_in_stage = 0;
      stage_start_version = run.learners.at(config.stages[acting_stage].controller)->version();
      constrained = training::constrainedNodes(run, acting_stage);
      stats.episodes = stats.successes = stats.violations = stats.mask_fallbacks = 0;  // per stage
      stats.episode_return_sum = 0;
      // A replacement is seeded by its own id too: it must not replay its predecessor's episodes.
      const std::uint64_t seed = training::stageSeed(config.seed, acting_stage) ^ (0xA24BAED4963EE407ULL * (o.index + 1)) ^
                                 (o.supersedes.empty() ? 0 : stableHash(o.id));
      actor =
          std::make_unique<actors::ActorLoop>(run.make_env, *run.analysis, training::actorConfigFor(config, acting_stage, seed));
      training::connectActor(*actor, run);
    }
    // The networks are loaded in place; only the versions recorded with each transition change here.
    if (run.feasibility) {
      for (const int node : run.feasibility->constraints()) {
        actor->setEstimator(node, &run.feasibility->estimator(node), run.feasibility->version(node));
      }
    }
    learner::ControllerLearner& learning = *run.learners.at(config.stages[acting_stage].controller);
    const std::uint64_t policy_version = learning.version();
    if (policy_version != counted_version) counted_version = policy_version, learning_steps_at_version = 0;
    std::uint64_t estimator_versions = 0;
    for (const int node : constrained) estimator_versions += inbox.estimatorVersion(node);
    if (estimator_versions != estimator_versions_seen)
      estimator_versions_seen = estimator_versions, batches_at_estimator_version = 0;
    const long consumed = static_cast<long>(policy_version - std::min(policy_version, stage_start_version));
    if ((share > 0 && learning_steps_at_version >= share) ||
        (per_batch && actors_n * batches_in_stage > consumed + actors_n - 1) ||
        (!constrained.empty() && batches_at_estimator_version >= kBatchesPerEstimatorVersion)) {
      wait("policy version " + std::to_string(policy_version) + " and estimator versions " + std::to_string(estimator_versions) +
               " used for all this actor may send with them",
           1ms);  // the learner's or the feasibility trainer's next version
      continue;
    }
    // The learner's schedules (DQN's epsilon) follow the stage's progress; the
    // actors are paced evenly, so this actor's own steps times their number is it.
    learning.setActingProgress(std::min(
        1.0f, static_cast<float>(own_steps_in_stage * actors_n) / static_cast<float>(config.stages[acting_stage].steps)));
    actor->setPolicyVersion(policy_version);
    policy_versions_used.insert(policy_version);
    rl::TransitionBatch batch = actor->collect(config.rollout_steps);
    last_collected = Clock::now();
    endpoints->transitions.publish(batch, acting_stage);  // lent, not copied
    ++batches_at_estimator_version;
    ++batches_in_stage;
    const long own = learning.ownSteps(batch);
    learning_steps_at_version += own;
    own_steps_in_stage += own;
    stats.env_steps += static_cast<std::uint64_t>(batch.size());
    // Where each slot's tree is and how often each node acts: the live view's tree.
    stats.node_steps.resize(run.analysis->progression().size() + 1, 0);
    stats.active_nodes.resize(static_cast<std::size_t>(actor->environments()), 0);
    for (int i = 0; i < batch.size(); ++i) {
      ++stats.node_steps[static_cast<std::size_t>(batch.node[i])];
      stats.active_nodes[batch.env[i]] = batch.node[i];
    }
    stats.stage = acting_stage;
    stats.policy_version = policy_version;
    stats.estimator_version = batch.size() ? batch.estimator_version.back() : 0;
    countEpisodes(actor->takeFinishedEpisodes());
  }
  if (actor) countEpisodes(actor->takeUnfinishedEpisodes());
  // Everything sent must arrive: wait for the readers' acknowledgments, then report.
  const bool acknowledged = endpoints->transitions.waitForAcknowledgments(60s);
  publishStats(true);
  // The learner and the feasibility trainer count the actors that finished from
  // these statistics. An actor stopped at once (a resumed run with every stage
  // done) may leave before their readers matched its writer: it stays until each
  // consumer of its transitions has them (a fixed 300 ms stay lost an actor's
  // report in 1 of 23 such resumes). Stopped by a signal, they may be gone: 1 s.
  const auto report_deadline = Clock::now() + (stopRequested() ? 1s : 10s);
  while (endpoints->transitions.matchedReaders() < consumers && Clock::now() < report_deadline) std::this_thread::sleep_for(5ms);
  const bool report_acknowledged =
      endpoints->stats_out.acknowledgedBy(endpoints->transitions.readerParticipants(),
                                          std::chrono::duration_cast<std::chrono::milliseconds>(report_deadline - Clock::now()));
  if (!report_acknowledged)
    std::cerr << o.id << ": the final statistics were not acknowledged by the " << consumers
              << " consumers of its transitions in time" << std::endl;
  nlohmann::ordered_json j;
  j["actor"] = o.id;
  j["batches_published"] = endpoints->transitions.published();
  j["transitions_published"] = stats.env_steps;  // every step an actor takes is published
  j["acknowledged"] = acknowledged;
  j["final_statistics_acknowledged"] = report_acknowledged;
  j["env_steps"] = stats.env_steps;
  j["episodes"] = stats.episodes;
  j["networks_loaded"] = inbox.loads();
  j["policy_versions_used"] = policy_versions_used;
  j["rejoins"] = rejoins;
  j["stopped_by_signal"] = stopRequested();
  j["rejected_messages"] =
      rejectedMessages(bad_weights, &bad_control, nullptr, malformed_control_before + endpoints->control_in.malformed());
  training::writeFileAtomically(std::filesystem::path(o.run_dir) / "actors" / (o.id + ".json"), j.dump(2) + "\n");
  return stopRequested() ? 130 : 0;
}

}  // namespace cbtrl::distributed
