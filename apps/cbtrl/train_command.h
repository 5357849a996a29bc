#pragma once
// `cbtrl train CONFIG [--seed N] [--out DIR]` and `cbtrl eval RUN [...]`.

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "cbtrl/view_command.h"

namespace cbtrl::apps {

struct TrainOptions {
  std::string config_path;
  std::vector<std::string> overrides;  ///< --set KEY=VALUE, in order
  std::optional<std::uint64_t> seed;
  std::string out_dir;  ///< default: runs/<env>/<method>-seed<N>
  bool quiet = false;
  ServeRequest serve;  ///< --serve PORT: the live view while the run goes
};
int runTrain(const TrainOptions& options, std::ostream& out, std::ostream& err);

struct EvalCommandOptions {
  std::string run_dir;
  int episodes = 1000;
  std::uint64_t seed = 20261213;
  bool with_pc = false;
  std::string setup;  ///< empty: the run's evaluation set-up
};
int runEval(const EvalCommandOptions& options, std::ostream& out, std::ostream& err);

}  // namespace cbtrl::apps
