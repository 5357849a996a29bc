#pragma once
// The launcher's progress line, once a second: the learner's stage and steps, the
// trainer's estimator, and the actors: how many were heard lately, which have gone
// silent (a stopped or cut-off actor, whose last statistics would otherwise look
// current), and their rate over the last interval rather than since the start.

#include <map>
#include <string>

#include "cbtrl/training/train_config.h"
#include "cbtrl/transport/transport.h"

namespace cbtrl::distributed {

class ProgressLine {
 public:
  /// Statistics older than this make a process silent (they come twice a second).
  static constexpr double kSilentAfterSeconds = 3.0;

  ProgressLine(const training::TrainConfig& config, int actors) : config_(config), actors_(actors) {}

  /// A process's statistics arrived at `seconds` since the launch.
  void heard(const std::string& process, double seconds) { heard_[process] = seconds; }

  /// The line at `seconds`, from the newest statistics of each process.
  std::string line(const std::map<std::string, transport::ProcessStats>& all, double seconds);

 private:
  const training::TrainConfig& config_;
  int actors_;
  std::map<std::string, double> heard_;
  double last_seconds_ = -1;
  double last_actor_steps_ = 0;
};

}  // namespace cbtrl::distributed
