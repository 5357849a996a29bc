#pragma once
// Running mean and variance of a stream of values (Welford's algorithm, merged in
// batches as Chan et al.), as Gymnasium's RunningMeanStd.

#include <cstdint>

namespace cbtrl::rl {

class RunningStats {
 public:
  void add(double x) {
    ++count_;
    const double delta = x - mean_;
    mean_ += delta / static_cast<double>(count_);
    m2_ += delta * (x - mean_);
  }
  std::int64_t count() const { return count_; }
  double mean() const { return mean_; }
  /// Population variance; 1 before the first value (so that dividing by it is a no-op).
  double variance() const { return count_ > 0 ? m2_ / static_cast<double>(count_) : 1.0; }

 private:
  std::int64_t count_ = 0;
  double mean_ = 0, m2_ = 0;
};

}  // namespace cbtrl::rl
