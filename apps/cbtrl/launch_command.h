#pragma once
// `cbtrl launch CONFIG --actors N [--domain D] [--seed S] [--out DIR]`: the
// distributed system on this machine (cbtrl/distributed/launcher.h).

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "cbtrl/view_command.h"

namespace cbtrl::apps {

struct LaunchCommandOptions {
  std::string config_path;
  std::vector<std::string> overrides;  ///< --set KEY=VALUE, in order; every process applies them
  int actors = 2;
  std::optional<int> domain;  ///< unset: distributed::domainFor(the run directory)
  std::optional<std::uint64_t> seed;
  std::string out_dir;  ///< default: runs/<env>/<method>-seed<N>-distributed
  std::string profiles;
  std::string security;          ///< DDS Security directory (scripts/make-certs.sh)
  int stall_seconds = 300;       ///< the learner's limit on a stage without transitions (0: none)
  int feasibility_restarts = 0;  ///< restarts of a feasibility trainer that dies
  int actor_restarts = 0;        ///< restarts of each actor that dies (under a new id)
  int learner_restarts = 0;      ///< restarts of a learner that dies (from its last finished stage)
  int restarts = 0;              ///< at least this many for every role
  std::string resume;            ///< a stopped run's directory to go on with (instead of config_path)
  bool quiet = false;
  bool no_shared_memory = false;  ///< every process on UDP over 127.0.0.1
  ServeRequest serve;             ///< --serve PORT: the live view while the run goes
};
int runLaunch(const LaunchCommandOptions& options, const char* argv0, std::ostream& out, std::ostream& err);

}  // namespace cbtrl::apps
