#pragma once
// `cbtrl check-estimator RUN [--episodes N] [--states N] [--seed S] [--json]`: a
// goal-reach-2d run's Q_Goal against the task's true feasibility.

#include <cstdint>
#include <iosfwd>
#include <string>

namespace cbtrl::apps {

struct CheckEstimatorOptions {
  std::string run_dir;
  int episodes = 300;
  int states = 1500;
  std::uint64_t seed = 20261213;
  bool json = false;
};
/// Prints the table (or JSON) and writes RUN/estimator_check.json and .md.
int runCheckEstimator(const CheckEstimatorOptions& options, std::ostream& out, std::ostream& err);

}  // namespace cbtrl::apps
