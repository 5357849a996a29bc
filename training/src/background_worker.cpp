#include "cbtrl/training/background_worker.h"

namespace cbtrl::training {

BackgroundWorker::BackgroundWorker(std::size_t capacity) : capacity_(capacity == 0 ? 1 : capacity), thread_([this] { run(); }) {}

BackgroundWorker::~BackgroundWorker() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void BackgroundWorker::submit(std::function<void()> job) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return queue_.size() < capacity_; });
  queue_.push_back(std::move(job));
  changed_.notify_all();
}

void BackgroundWorker::wait() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return queue_.empty() && !busy_; });
  if (failed_) {
    const std::exception_ptr e = failed_;
    failed_ = nullptr;
    std::rethrow_exception(e);
  }
}

void BackgroundWorker::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, nothing left
    std::function<void()> job = std::move(queue_.front());
    queue_.pop_front();
    busy_ = true;
    const bool skip = failed_ != nullptr;
    lock.unlock();
    changed_.notify_all();  // a slot is free
    std::exception_ptr error;
    if (!skip) {
      try {
        job();
      } catch (...) {
        error = std::current_exception();
      }
    }
    lock.lock();
    if (error && !failed_) failed_ = error;
    busy_ = false;
    changed_.notify_all();
  }
}

}  // namespace cbtrl::training
