#pragma once
// Which transition batches a consumer has received, per actor: the check that
// every batch an actor published arrives exactly once (sequence numbers 0..n-1).

#include <cstdint>
#include <map>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

namespace cbtrl::distributed {

class DeliveryLedger {
 public:
  DeliveryLedger() = default;
  /// A consumer that replaced a dead one (a restarted learner): each actor's record
  /// begins at the first of its batches that arrives here (the oldest its writer
  /// still kept); those before were its predecessor's and are not missed here.
  static DeliveryLedger joiningLate() {
    DeliveryLedger l;
    l.late_ = true;
    return l;
  }
  /// Records one arrival; false if that batch had already arrived (a duplicate).
  bool record(const std::string& actor, std::uint64_t sequence);
  /// Also counts, per actor, the newest policy and estimator versions its transitions were acted with.
  void noteVersions(const std::string& actor, std::uint64_t policy_version, std::uint64_t estimator_version);
  /// Every batch 0..published-1 of the actor has arrived.
  bool complete(const std::string& actor, std::uint64_t published) const;
  std::uint64_t received(const std::string& actor) const;
  /// Per actor n: its batches 0..n-1 have all arrived.
  std::map<std::string, std::uint64_t> contiguous() const;
  std::uint64_t duplicates() const { return duplicates_; }
  /// Per actor: received, duplicates, the first missing sequence number, newest
  /// versions used (joining late: also where its record began, `joined_at`).
  nlohmann::json toJson() const;

 private:
  struct Actor {
    bool seen = false;
    std::uint64_t joined_at = 0;    // joining late: the first sequence number received
    std::uint64_t contiguous = 0;   // 0..contiguous-1 have all arrived (or were before joined_at)
    std::set<std::uint64_t> ahead;  // arrived beyond a gap
    std::uint64_t duplicates = 0;
    std::uint64_t max_policy_version = 0, max_estimator_version = 0;
  };
  std::map<std::string, Actor> actors_;
  std::uint64_t duplicates_ = 0;
  bool late_ = false;
};

}  // namespace cbtrl::distributed
