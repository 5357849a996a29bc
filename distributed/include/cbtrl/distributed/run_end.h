#pragma once
// The end of a distributed run: after the learner publishes stop, every actor
// reports how many batches it published and ends; a consumer keeps taking
// transitions until it has all of them, so that nothing in flight is lost.

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include "cbtrl/distributed/batch_gate.h"
#include "cbtrl/distributed/delivery_ledger.h"
#include "cbtrl/training/run_recorder.h"
#include "cbtrl/transport/transport.h"

namespace cbtrl::distributed {

/// Actors' newest statistics, from the stats topic (learner and feasibility trainer left out).
class ActorRoster {
 public:
  /// Statistics that do not fit the run (statsProblem) are dropped into `rejections`.
  ActorRoster(RunShape shape, Rejections& rejections) : shape_(shape), rejections_(rejections) {}
  void update(transport::StatsSubscriber& in, std::chrono::milliseconds wait);
  const std::map<std::string, transport::ProcessStats>& actors() const { return actors_; }
  /// Whether another actor said it replaces this one (a restart after its death):
  /// it will never finish, and its last batches may have died with it.
  bool superseded(const std::string& actor) const;
  /// Finished actors that no other replaces.
  int finished() const;
  /// Per superseded actor: its replacement, the batches it last said it had
  /// published and those `ledger` received of them.
  nlohmann::json supersededJson(const DeliveryLedger& ledger) const;
  /// What each actor last reported, one line (stage, versions, batches): for errors.
  std::string describe() const;
  /// The episodes and violations of stage `stage` the actors acting in it reported last.
  training::EpisodeTotals stageTotals(std::size_t stage) const;
  /// The violations in stage `stage` of every actor heard from, by its newest statistics.
  long stageViolations(std::size_t stage) const;

 private:
  RunShape shape_;
  Rejections& rejections_;
  std::map<std::string, transport::ProcessStats> actors_;
};

bool isActorName(const std::string& process);

/// Takes transitions (those the gate admits and the ledger has not seen go to
/// `consume`; duplicates are counted by the ledger) until at least `expected_actors` actors have finished, every actor
/// that sent anything has finished (or been superseded by a replacement), and all their batches arrived. Returns an
/// empty string when done, else what is missing after `limit`.
std::string drainActors(transport::TransitionSubscriber& transitions, transport::StatsSubscriber& stats, BatchGate& gate,
                        DeliveryLedger& ledger, ActorRoster& roster, int expected_actors,
                        const std::function<void(transport::ReceivedTransitions&&)>& consume, std::chrono::seconds limit);

/// How long a consumer waits for the actors at the end: shorter when this process
/// was told to stop (its peers are being stopped too, or have died).
std::chrono::seconds drainLimit();

/// The weights, run control and statistics a process dropped, for its report:
/// counts and the table per sender (a null kind is one the process does not
/// read); `malformed_control` counts control samples the transport could not read.
nlohmann::ordered_json rejectedMessages(const Rejections& weights, const Rejections* control, const Rejections* stats,
                                        long malformed_control);

/// run_dir/delivery/<consumer>.json: complete, what is missing, duplicates, the
/// ledger per actor, and the consumer's own `extra` fields.
void writeDeliveryReport(const std::filesystem::path& run_dir, const std::string& consumer, const std::string& missing,
                         const DeliveryLedger& ledger, const nlohmann::ordered_json& extra);

}  // namespace cbtrl::distributed
