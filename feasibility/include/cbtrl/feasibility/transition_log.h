#pragma once
// The feasibility trainer's dataset on disk: an append-only file of transition
// batches, so that a restarted trainer reads back everything it had received.
// Each record is length-prefixed and CRC-checked. A record cut short by a crash
// (the file ends inside it) is dropped when the log is opened, and the file is
// truncated to the last whole record; a whole record with a bad CRC is
// corruption and an error naming the file and offset (the file is left as it is).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

#include "cbtrl/rl/transition_batch.h"

namespace cbtrl::feasibility {

class TransitionLogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a log's transitions are, written in its header (format 3), so that a run
/// refuses data it cannot use before reading any of it: the environment, its sizes,
/// and a fingerprint of the transform the actors applied to the observations
/// before they were stored (offsets, scales, clips). The same states stored under
/// another transform are other inputs to an estimator, and a 2.4 GB prior dataset
/// of the warehouse from before its observation clip loaded silently. All empty
/// in a log of format 1 or 2.
struct DatasetIdentity {
  std::string environment;
  int observations = 0;
  int actions = 0;
  std::string observation_transform;
  bool known() const { return !environment.empty(); }
  bool operator==(const DatasetIdentity&) const = default;
};
/// How `found` differs from `expected`, field by field ("environment is goal_reach_2d,
/// not warehouse"); empty if they agree.
std::string identityMismatch(const DatasetIdentity& expected, const DatasetIdentity& found);

/// One batch as it was received: who sent it, its sequence number and stage.
struct LoggedBatch {
  std::string actor;
  std::uint64_t sequence = 0;
  std::uint32_t stage = 0;
  rl::TransitionBatch batch;
};

/// Reads a log without changing it (a prior dataset, another run's log): every
/// whole record goes to `replay`, in order. A torn last record is skipped (its
/// bytes are returned); a bad magic, format version or CRC throws as the log does.
/// With `expected` known, a log whose header names another identity throws before
/// any record is read; `found` (if given) receives the header's identity.
std::uint64_t readTransitionLog(const std::filesystem::path& path, const std::function<void(LoggedBatch&&)>& replay,
                                long* records = nullptr, const DatasetIdentity& expected = {}, DatasetIdentity* found = nullptr);

class TransitionLog {
 public:
  using ReplayFn = std::function<void(LoggedBatch&&)>;
  /// Opens or creates the log; every whole record already in it goes to `replay`, in
  /// order. A new log records `identity` in its header; an existing one that names
  /// another identity is refused before anything is replayed (TransitionLogError).
  TransitionLog(const std::filesystem::path& path, const ReplayFn& replay, const DatasetIdentity& identity = {});
  const DatasetIdentity& identity() const { return identity_; }
  ~TransitionLog();
  TransitionLog(const TransitionLog&) = delete;
  TransitionLog& operator=(const TransitionLog&) = delete;

  /// Appends one record (written to the kernel at once: a crash of the process loses nothing).
  void append(const LoggedBatch& record);
  /// The same without a LoggedBatch to build: the batch is not copied.
  void append(const std::string& actor, std::uint64_t sequence, std::uint32_t stage, const rl::TransitionBatch& batch);
  /// fdatasync: the records so far survive a crash of the machine too.
  void sync();

  long records() const { return records_; }
  std::uint64_t bytes() const { return bytes_; }
  /// Bytes of a torn last record dropped when the log was opened.
  std::uint64_t droppedTailBytes() const { return dropped_tail_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  DatasetIdentity identity_;
  int fd_ = -1;
  long records_ = 0;
  std::uint64_t bytes_ = 0, dropped_tail_ = 0;
};

}  // namespace cbtrl::feasibility
