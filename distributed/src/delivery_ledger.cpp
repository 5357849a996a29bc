#include "cbtrl/distributed/delivery_ledger.h"

#include <algorithm>

namespace cbtrl::distributed {

bool DeliveryLedger::record(const std::string& actor, std::uint64_t sequence) {
  Actor& a = actors_[actor];
  if (late_ && !a.seen) a.contiguous = a.joined_at = sequence;
  a.seen = true;
  if (sequence < a.contiguous || !a.ahead.insert(sequence).second) {
    ++a.duplicates;
    ++duplicates_;
    return false;
  }
  while (!a.ahead.empty() && *a.ahead.begin() == a.contiguous) {
    a.ahead.erase(a.ahead.begin());
    ++a.contiguous;
  }
  return true;
}

void DeliveryLedger::noteVersions(const std::string& actor, std::uint64_t policy_version, std::uint64_t estimator_version) {
  Actor& a = actors_[actor];
  a.max_policy_version = std::max(a.max_policy_version, policy_version);
  a.max_estimator_version = std::max(a.max_estimator_version, estimator_version);
}

bool DeliveryLedger::complete(const std::string& actor, std::uint64_t published) const {
  if (published == 0) return true;
  const auto it = actors_.find(actor);
  return it != actors_.end() && it->second.contiguous >= published;
}

std::uint64_t DeliveryLedger::received(const std::string& actor) const {
  const auto it = actors_.find(actor);
  return it == actors_.end() ? 0 : it->second.contiguous - it->second.joined_at + it->second.ahead.size();
}

std::map<std::string, std::uint64_t> DeliveryLedger::contiguous() const {
  std::map<std::string, std::uint64_t> out;
  for (const auto& [id, a] : actors_) out[id] = a.contiguous;
  return out;
}

nlohmann::json DeliveryLedger::toJson() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [id, a] : actors_) {
    j[id] = {{"received", received(id)},
             {"contiguous", a.contiguous},
             {"duplicates", a.duplicates},
             {"first_missing", a.ahead.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.contiguous)},
             {"max_policy_version_used", a.max_policy_version},
             {"max_estimator_version_used", a.max_estimator_version}};
    if (late_) j[id]["joined_at"] = a.joined_at;
  }
  return j;
}

}  // namespace cbtrl::distributed
