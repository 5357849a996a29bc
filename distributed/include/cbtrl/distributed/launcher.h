#pragma once
// `cbtrl launch`: the whole distributed system on one machine. Starts the
// learner, the feasibility trainer and N actors as separate processes on one
// DDS domain, shows one progress view, and stops them all. If a process dies,
// says which and why, stops the others and fails; never leaves a process or a
// shared-memory segment behind.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace cbtrl::distributed {

struct LaunchOptions {
  std::string config_path;
  std::vector<std::string> overrides;  ///< --set KEY=VALUE, passed to every process
  int actors = 2;
  int domain = 0;
  std::optional<std::uint64_t> seed;
  std::filesystem::path run_dir;
  std::string profiles;
  std::string security_dir;  ///< DDS Security files for every process (scripts/make-certs.sh); empty: none
  int stall_seconds = 300;   ///< passed to the learner (--stall-timeout)
  /// Times a feasibility trainer that dies is started again (it goes on from its
  /// log and checkpoints); 0: its death ends the run, like any other process's.
  int feasibility_restarts = 0;
  /// Times each actor that dies is started again, under a new id (<id>.r<k>) that
  /// supersedes the dead one; 0: an actor's death ends the run.
  int actor_restarts = 0;
  /// Times a learner that dies is started again (--incarnation k): it goes on from
  /// the run's last finished stage, which it trains again from its start; 0: its
  /// death ends the run.
  int learner_restarts = 0;
  std::filesystem::path bin_dir;  ///< where cbtrl-actor, cbtrl-learner, cbtrl-feasibility are
  bool progress = true;           ///< one progress line a second on stderr
  bool shared_memory = true;      ///< false: every process talks UDP on 127.0.0.1 only (the network path, measured on one host)
  /// run_dir holds a run that stopped before its end (Ctrl-C, a failure): go on
  /// with it. Its own config.yaml is the config (config_path, overrides and seed are
  /// not used); the learner is its next incarnation, from the last finished stage;
  /// the feasibility trainer goes on from its log; actors run under new ids
  /// (actor-<i>.resume<n>) that supersede the last ones.
  bool resume = false;
};

/// Returns the exit code: 0 when the run finished, 1 when a process failed, 130 when
/// interrupted. A run directory that already holds files is refused (another run's
/// log would be taken for this run's restart): give a new one, remove it, or resume
/// the run in it (`resume`; a finished run, or a directory without a launch, is refused).
int launch(const LaunchOptions& options);

/// The default DDS domain of a launch into `run_dir`: 1..232 from a hash of its
/// absolute path, so that launches do not sit on domain 0, where every other DDS
/// (and ROS 2) application is by default, and two runs rarely share one.
int domainFor(const std::filesystem::path& run_dir);

}  // namespace cbtrl::distributed
