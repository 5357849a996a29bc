#pragma once
// How far a run's coordinator has got, written after each finished stage
// (RUN/progress.json) with that stage's checkpoints: what a restarted learner
// needs to go on from the next stage instead of from the beginning.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cbtrl/training/trainer.h"

namespace cbtrl::training {

struct RunProgress {
  std::size_t stages_done = 0;  ///< stages 0..stages_done-1 are finished and checkpointed
  long env_steps = 0;           ///< of the whole run at that point
  double wall_seconds = 0;      ///< of the whole run at that point
  long batches_from_an_earlier_stage = 0;
  /// Per actor: its batches 0..n-1 are in the totals above (a restarted learner,
  /// given them again from the actors' history, does not count them twice).
  std::map<std::string, std::uint64_t> batches_counted;
  std::vector<StageSummary> stages;  ///< one per finished stage
};

/// Writes RUN/progress.json atomically.
void writeRunProgress(const std::filesystem::path& run_dir, const RunProgress& progress);

/// Reads RUN/progress.json; nullopt if there is none (no stage finished yet).
/// Throws std::runtime_error naming the file if it is malformed or does not fit
/// `config` (more stages than the config has, a stage of another controller).
std::optional<RunProgress> readRunProgress(const std::filesystem::path& run_dir, const TrainConfig& config);

}  // namespace cbtrl::training
