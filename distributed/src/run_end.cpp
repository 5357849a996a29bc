#include "cbtrl/distributed/run_end.h"

#include "cbtrl/distributed/message_checks.h"
#include "cbtrl/distributed/process.h"
#include "cbtrl/training/run_files.h"

namespace cbtrl::distributed {

bool isActorName(const std::string& process) { return process != "learner" && process != "feasibility"; }

void ActorRoster::update(transport::StatsSubscriber& in, std::chrono::milliseconds wait) {
  for (auto& s : in.take(wait)) {
    if (!isActorName(s.process)) continue;
    if (const std::string problem = statsProblem(s, shape_); !problem.empty()) {
      rejections_.add(s.process, "statistics", problem);
      continue;
    }
    actors_[s.process] = std::move(s);
  }
}

bool ActorRoster::superseded(const std::string& actor) const {
  for (const auto& [id, s] : actors_) {
    if (s.supersedes == actor) return true;
  }
  return false;
}

int ActorRoster::finished() const {
  int n = 0;
  for (const auto& [id, s] : actors_) n += s.finished && !superseded(id);
  return n;
}

nlohmann::json ActorRoster::supersededJson(const DeliveryLedger& ledger) const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [id, s] : actors_) {
    if (s.supersedes.empty()) continue;
    const auto old = actors_.find(s.supersedes);
    j[s.supersedes] = {{"by", id},
                       {"published_last_reported", old == actors_.end() ? 0 : old->second.batches_published},
                       {"received", ledger.received(s.supersedes)}};
  }
  return j;
}

std::string ActorRoster::describe() const {
  if (actors_.empty()) return "no actor has reported";
  std::string out;
  for (const auto& [id, s] : actors_) {
    if (!out.empty()) out += "; ";
    out += id + ": stage " + std::to_string(s.stage) + ", policy version " + std::to_string(s.policy_version) +
           ", estimator version " + std::to_string(s.estimator_version) + ", " + std::to_string(s.batches_published) +
           " batches published" + (s.finished ? ", finished" : "") + (superseded(id) ? ", superseded" : "");
  }
  return out;
}

training::EpisodeTotals ActorRoster::stageTotals(std::size_t stage) const {
  training::EpisodeTotals t;
  for (const auto& [id, s] : actors_) {
    if (s.stage != stage) continue;  // its counts are of another stage
    t += {static_cast<long>(s.episodes), static_cast<long>(s.successes), static_cast<long>(s.mask_fallbacks),
          s.episode_return_sum, static_cast<long>(s.violations)};
  }
  return t;
}

long ActorRoster::stageViolations(std::size_t stage) const {
  long total = 0;
  for (const auto& [id, s] : actors_) {
    if (stage < s.violations_by_stage.size()) total += static_cast<long>(s.violations_by_stage[stage]);
  }
  return total;
}

nlohmann::ordered_json rejectedMessages(const Rejections& weights, const Rejections* control, const Rejections* stats,
                                        long malformed_control) {
  nlohmann::ordered_json j;
  j["weights"] = {{"rejected", weights.count()}, {"senders", weights.toJson()}};
  if (control) {
    j["control"] = {
        {"rejected", control->count() + malformed_control}, {"malformed", malformed_control}, {"senders", control->toJson()}};
  }
  if (stats) j["statistics"] = {{"rejected", stats->count()}, {"senders", stats->toJson()}};
  return j;
}

std::string drainActors(transport::TransitionSubscriber& transitions, transport::StatsSubscriber& stats, BatchGate& gate,
                        DeliveryLedger& ledger, ActorRoster& roster, int expected_actors,
                        const std::function<void(transport::ReceivedTransitions&&)>& consume, std::chrono::seconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  std::string missing;
  for (;;) {
    for (auto& r : transitions.take(std::chrono::milliseconds(20))) {
      if (gate.admit(r) && ledger.record(r.actor, r.sequence)) consume(std::move(r));
    }
    roster.update(stats, std::chrono::milliseconds(0));
    missing.clear();
    if (roster.finished() < expected_actors) {
      missing = std::to_string(roster.finished()) + " of " + std::to_string(expected_actors) + " actors finished";
    }
    for (const auto& [id, s] : roster.actors()) {
      if (roster.superseded(id)) continue;  // it died: what it sent before is kept, the rest died with it
      if (!s.finished)
        missing += (missing.empty() ? "" : "; ") + id + " has not finished";
      else if (!ledger.complete(id, s.batches_published)) {
        missing += (missing.empty() ? "" : "; ") + id + ": " + std::to_string(ledger.received(id)) + " of " +
                   std::to_string(s.batches_published) + " batches arrived";
      }
    }
    if (missing.empty()) return missing;
    if (std::chrono::steady_clock::now() > deadline) return missing;
  }
}

std::chrono::seconds drainLimit() { return stopRequested() ? std::chrono::seconds(5) : std::chrono::seconds(60); }

void writeDeliveryReport(const std::filesystem::path& run_dir, const std::string& consumer, const std::string& missing,
                         const DeliveryLedger& ledger, const nlohmann::ordered_json& extra) {
  nlohmann::ordered_json j;
  j["consumer"] = consumer;
  j["complete"] = missing.empty();
  j["missing"] = missing;
  j["duplicates"] = ledger.duplicates();
  for (const auto& [key, value] : extra.items()) j[key] = value;
  j["actors"] = ledger.toJson();
  training::writeFileAtomically(run_dir / "delivery" / (consumer + ".json"), j.dump(2) + "\n");
}

}  // namespace cbtrl::distributed
