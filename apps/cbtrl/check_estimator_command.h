#pragma once
// `cbtrl check-estimator RUN [--episodes N] [--states N] [--seed S] [--json]`: a
// goal-reach-2d run's Q_Goal against the task's true feasibility.
// `cbtrl check-estimator RUN --dataset LOG`: for any environment, how far ahead the
// run's masks see the violations in a transition log (training::checkMaskForesight).
// `cbtrl check-estimator RUN --escapes SETUP [--episodes N] [--seed S] [--horizon H]`:
// whether the failures of that set-up's controller were avoidable k steps ahead,
// and whether its mask knew (training::checkFailureEscapes).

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
  /// A transition log to check the masks' foresight on; empty: the goal-reach-2d check,
  /// or for another environment the run's own feasibility/transitions.log.
  std::string dataset;
  /// A flat stage's set-up whose failures to check for escapes; empty: not that check.
  std::string escapes_setup;
  int horizon = 80;  ///< steps an escape must last
};
/// Prints the table (or JSON) and writes RUN/estimator_check.json and .md (the
/// foresight check: RUN/mask_foresight.json and .md; the escape check:
/// RUN/escapes_<set-up>.json and .md).
int runCheckEstimator(const CheckEstimatorOptions& options, std::ostream& out, std::ostream& err);

}  // namespace cbtrl::apps
