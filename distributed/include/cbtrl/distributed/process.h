#pragma once
// The processes of the distributed system (docs/distributed.md): actors, the
// learner (the run's coordinator) and the feasibility trainer. Each reads the
// same training config, joins one DDS domain and writes into one run directory.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cbtrl/training/train_config.h"
#include "cbtrl/transport/transport.h"

namespace cbtrl::distributed {

enum class Role { Actor, Learner, Feasibility };
std::string binaryName(Role role);  ///< "cbtrl-actor", ...

struct ProcessOptions {
  std::string config_path;
  std::vector<std::string> overrides;  ///< --set KEY=VALUE over the config, as the launcher was given them
  std::string run_dir;
  std::string run_id;  ///< control of other runs on the domain is ignored
  std::string id;      ///< the process's name: "actor-0", "learner", "feasibility"
  int domain = 0;
  std::string profiles;       ///< Fast DDS XML profiles; empty: local-only defaults
  bool shared_memory = true;  ///< with the local-only defaults: false is UDP on 127.0.0.1 alone
  std::string security_dir;   ///< DDS Security files (scripts/make-certs.sh); empty: none
  /// Across hosts (docs/deploy.md): --network udp, --interface IP, --discovery-server
  /// IP:PORT[;...] (or CBTRL_DISCOVERY_SERVER), --discovery-timeout S.
  transport::Network network = transport::Network::Local;
  std::string interface_address;
  std::vector<transport::DiscoveryServer> discovery_servers;
  int discovery_timeout_seconds = 30;
  Role role = Role::Actor;
  std::optional<std::uint64_t> seed;
  /// Learner, feasibility trainer: actors to wait for at the end (0: those seen).
  /// Actors: how many share the run, for each one's share of a PPO batch.
  int actors = 0;
  int index = 0;  ///< actor: its index, for its seed
  /// Learner: a stage that receives no transitions for this long ends the run with
  /// an error naming what the actors last reported (0: wait for ever).
  int stall_seconds = 300;
  /// Learner: 0 for the run's first learner; k for its k-th restart (the
  /// launcher's), which resumes the run from its last finished stage.
  int incarnation = 0;
  /// Actor, feasibility trainer: a peer unmatched for this long (the actor: a reader
  /// of its transitions, a writer of networks or of control; the trainer: the run
  /// control) makes the process join again as a new participant (0: never). Under
  /// DDS Security, Fast DDS 2.9 can leave a pair of endpoints of processes that
  /// start together unmatched for good (docs/security.md); a new participant is
  /// authenticated and matched afresh.
  int rejoin_seconds = 15;
  /// Actor: the id of the actor this one replaces (the launcher's restart of a dead
  /// actor), told to the consumers so that they stop waiting for it.
  std::string supersedes;
};

/// Parses the command line of `role` (--help prints the usage) and runs the process.
/// Returns the exit code: 0 done, 1 error (printed with the process name), 130 stopped by a signal.
int processMain(Role role, int argc, char** argv);

/// SIGINT and SIGTERM request a clean stop; processes poll this.
void installStopHandlers();
bool stopRequested();

training::TrainConfig loadProcessConfig(const ProcessOptions& options);
/// The DDS partition of a run's topics: another run on the same domain never matches.
std::string runPartition(const std::string& run_id);
/// FNV-1a of `text`: the same on every build and host (a run's default domain, a replacement actor's seed).
std::uint64_t stableHash(std::string_view text);
transport::TransportOptions transportOptions(const ProcessOptions& options);

int runActor(const ProcessOptions& options);
int runLearner(const ProcessOptions& options);
int runFeasibility(const ProcessOptions& options);

}  // namespace cbtrl::distributed
