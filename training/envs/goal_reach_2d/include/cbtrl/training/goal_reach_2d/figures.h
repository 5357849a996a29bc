#pragma once
// goal-reach-2d's figures of a run.

#include <filesystem>
#include <string>

namespace cbtrl::training {
struct EvalResult;
struct RunContext;
}  // namespace cbtrl::training

namespace cbtrl::training::goal_reach_2d {

/// Recorded evaluation episodes over the arena, coloured by the acting controller.
void writeTrajectories(const std::filesystem::path& path, const EvalResult& result, const std::string& title);
/// V_node(x, y, 0, 0) = max_u Q over the arena, and the mask at one state.
void writeFeasibilityMap(const std::filesystem::path& path, RunContext& run, int node, const std::string& title);

}  // namespace cbtrl::training::goal_reach_2d
