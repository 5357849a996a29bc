#pragma once
// RUN/live/processes.json: what the local launcher last heard from each process
// (its ProcessStats) and whether the process runs, rewritten four times a second
// for the live view (cbtrl view, cbtrl launch --serve), which reads only files.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cbtrl/transport/transport.h"

namespace cbtrl::distributed {

struct ProcessState {
  std::string name;  ///< "learner", "feasibility", "actor-0", ...
  int pid = -1;
  bool running = false;
  int exit_code = -1;  ///< once it ended: its exit code, 128 + the signal that killed it
};

class LiveStatus {
 public:
  /// `nodes`: the tree's action nodes (node_steps has nodes + 1 entries, 0: none).
  LiveStatus(const std::filesystem::path& run_dir, int nodes);

  /// The status at `seconds` since the launch: per process its statistics, the
  /// lag of its policy and estimator behind the learner's and the trainer's, and
  /// the steps each node acted in the last interval: since the newest earlier call
  /// at least a second before (statistics arrive twice a second, so a shorter
  /// interval would often show none), or since the first call.
  nlohmann::ordered_json update(const std::map<std::string, transport::ProcessStats>& stats,
                                const std::vector<ProcessState>& processes, double seconds);
  /// update(), written atomically to RUN/live/processes.json.
  void write(const std::map<std::string, transport::ProcessStats>& stats, const std::vector<ProcessState>& processes,
             double seconds);

 private:
  std::filesystem::path path_;
  int nodes_;
  struct Snapshot {
    double seconds = 0;
    std::map<std::string, std::vector<std::uint64_t>> node_steps;  // by process
  };
  std::vector<Snapshot> history_;  // the calls of about the last second, oldest first
};

}  // namespace cbtrl::distributed
