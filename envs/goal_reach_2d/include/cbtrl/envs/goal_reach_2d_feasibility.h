#pragma once
// The true feasibility of goal-reach-2d's C_Goal (= not U), from the spec's model,
// to check learned estimators against: can the agent be kept out of U for ever?
//
// The slope L always carries the agent into U, so a state in U or on L is
// infeasible. Elsewhere the two axes move independently (each has its own
// acceleration, speed clip and walls) until the agent is on U or L, which is the
// rectangle [2, 18] x [3, 7]: both coordinates in their bands at once. A state is
// feasible if some sequence of `kHorizon` actions keeps the agent off the
// rectangle and leaves one axis outside its band, at least kRestMargin from it,
// at a speed of at most 0.1 m/s, where alternating +-1 m/s^2 holds it for ever.
// Braking from full speed takes 4 steps, so 6 steps decide every state; a state
// needing a longer manoeuvre would be reported infeasible (none is known).

#include <array>
#include <vector>

namespace cbtrl::envs {

struct GoalReach2dState {
  double x = 0, y = 0, vx = 0, vy = 0;
};

struct GoalReach2dFeasibility {
  static constexpr int kHorizon = 6;
  static constexpr double kRestSpeed = 0.1 + 1e-9;
  static constexpr double kRestMargin = 0.05;

  /// The state after `action` by the spec's model (not Box2D), from a state off the slope.
  static GoalReach2dState step(const GoalReach2dState& s, int action);
  /// Whether the state can be kept out of U for ever; `witness`, if given and the
  /// state is feasible, gets kHorizon actions that do it.
  static bool feasible(const GoalReach2dState& s, std::vector<int>* witness = nullptr);
  /// Q*(s, a) >= 0 for every action a: the state after it is feasible.
  static std::array<bool, 25> feasibleActions(const GoalReach2dState& s);
};

}  // namespace cbtrl::envs
