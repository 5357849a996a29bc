#pragma once
// violations.csv: one row per progress-constraint violation, with where it
// happened (stage, episode and step, node, action, whether the mask had to fall
// back, the conditions blamed, the raw observation), so that a run's violations
// can be looked at one by one. The single-process trainer writes RUN/violations.csv;
// each actor process writes RUN/actors/<id>_violations.csv (with an `actor`
// column, env_steps its own), which the local launcher merges into RUN/violations.csv.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cbtrl/actors/actor_loop.h"
#include "cbtrl/training/run_files.h"

namespace cbtrl::training {

class ViolationLog {
 public:
  /// Removes a stale file at `path`: the file exists only if this run has a violation.
  /// A non-empty `actor` adds a first column with that id.
  ViolationLog(std::filesystem::path path, std::vector<std::string> observation_names, std::string actor = {});

  /// Appends the episodes' violation events; `controller` names the stage (stageName).
  void record(std::size_t stage, const std::string& controller, long env_steps,
              const std::vector<actors::EpisodeRecord>& episodes);
  long rows() const { return rows_; }

 private:
  std::filesystem::path path_;
  std::vector<std::string> observation_names_;
  std::string actor_;
  std::optional<CsvWriter> out_;
  long rows_ = 0;
};

/// Concatenates the actors' files (`*_violations.csv` in `actors_dir`, in name
/// order, one header) into `merged`; writes nothing if there are none. Returns the
/// rows written. Throws std::runtime_error naming a file whose header differs.
long mergeViolationLogs(const std::filesystem::path& actors_dir, const std::filesystem::path& merged);

}  // namespace cbtrl::training
