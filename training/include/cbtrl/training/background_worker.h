#pragma once
// Runs jobs on a thread of its own, one after another in the order they were
// submitted, so that work whose result the caller does not need at once (the
// feasibility trainer's dataset and updates) uses the second core without
// changing what is computed. wait() returns once every submitted job has run
// and rethrows the first job's exception, if any (later jobs are then skipped).

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace cbtrl::training {

class BackgroundWorker {
 public:
  /// At most `capacity` jobs wait; submit() blocks while the queue is full.
  explicit BackgroundWorker(std::size_t capacity = 16);
  ~BackgroundWorker();
  BackgroundWorker(const BackgroundWorker&) = delete;
  BackgroundWorker& operator=(const BackgroundWorker&) = delete;

  void submit(std::function<void()> job);
  void wait();

 private:
  void run();
  std::size_t capacity_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::function<void()>> queue_;
  bool busy_ = false, stopping_ = false;
  std::exception_ptr failed_;
  std::thread thread_;
};

}  // namespace cbtrl::training
