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
std::uint64_t readTransitionLog(const std::filesystem::path& path, const std::function<void(LoggedBatch&&)>& replay,
                                long* records = nullptr);

class TransitionLog {
 public:
  using ReplayFn = std::function<void(LoggedBatch&&)>;
  /// Opens or creates the log; every whole record already in it goes to `replay`, in order.
  TransitionLog(const std::filesystem::path& path, const ReplayFn& replay);
  ~TransitionLog();
  TransitionLog(const TransitionLog&) = delete;
  TransitionLog& operator=(const TransitionLog&) = delete;

  /// Appends one record (written to the kernel at once: a crash of the process loses nothing).
  void append(const LoggedBatch& record);
  /// fdatasync: the records so far survive a crash of the machine too.
  void sync();

  long records() const { return records_; }
  std::uint64_t bytes() const { return bytes_; }
  /// Bytes of a torn last record dropped when the log was opened.
  std::uint64_t droppedTailBytes() const { return dropped_tail_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  long records_ = 0;
  std::uint64_t bytes_ = 0, dropped_tail_ = 0;
};

}  // namespace cbtrl::feasibility
