#pragma once
// What a restarted feasibility trainer needs besides its dataset
// (RUN/feasibility/state.json): the stage it trained for, the newest version it
// published of each node (actors ignore versions at or below the one they hold,
// so numbering must go on from there), and the nodes whose kept estimator came
// back in that stage. Rewritten at every publication; the weights themselves are
// checkpointed once a second.
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>

namespace cbtrl::distributed {

struct RestartState {
  long stage = -1;
  std::map<int, std::uint64_t> versions;
  std::set<int> held;
  long checkpoint_stage = -1;  ///< the stage the estimator checkpoints were last saved in
};

void writeRestartState(const std::filesystem::path& path, const RestartState& state);

/// The state written last; a default one if there is no file. Throws
/// std::runtime_error naming the file if it is malformed.
RestartState readRestartState(const std::filesystem::path& path);

}  // namespace cbtrl::distributed
