#pragma once
// goal-reach-2d's learned feasibility as the live view draws it: V = max_u Q over
// the arena at rest, and the mask of the 5 x 5 accelerations at one state.

#include <span>

#include <nlohmann/json.hpp>

namespace cbtrl::training {
struct RunContext;
}  // namespace cbtrl::training

namespace cbtrl::training::goal_reach_2d {

/// Grid over the arena (x right, y up, velocity 0) with U, L and the goal disc.
nlohmann::ordered_json feasibilityMap(RunContext& run, int node, int columns, int rows);
/// The mask at (x, y, vx, vy); std::invalid_argument for a state off the arena or too fast.
nlohmann::ordered_json feasibilityMask(RunContext& run, int node, std::span<const double> state);

}  // namespace cbtrl::training::goal_reach_2d
