#include "cbtrl/envs/goal_reach_2d_feasibility.h"

#include <algorithm>
#include <cmath>

#include "cbtrl/envs/goal_reach_2d.h"

namespace cbtrl::envs {

namespace {
using C = GoalReach2dConstants;
using F = GoalReach2dFeasibility;

struct Axis {
  double p, v;
};

// One axis of the spec's step (off the slope): accelerate, clip, move, wall rule.
Axis stepAxis(Axis s, int accel, double length) {
  double v = std::clamp(s.v + accel * C::kDt, -C::kMaxSpeed, C::kMaxSpeed);
  const double p = s.p + v * C::kDt;
  if (p <= 0.0 || p >= length) v = 0.0;
  return {std::clamp(p, 0.0, length), v};
}

// The rectangle U + L is both coordinates in their bands.
struct Band {
  double lo, hi, length;
  bool inside(double p) const { return p >= lo && p <= hi; }
  bool restsOutside(Axis s) const {
    return std::fabs(s.v) <= F::kRestSpeed && (s.p < lo - F::kRestMargin || s.p > hi + F::kRestMargin);
  }
};
constexpr Band kXBand{C::kSlopeX0, C::kUnsafeX1, C::kWidth};
constexpr Band kYBand{C::kUnsafeY0, C::kUnsafeY1, C::kHeight};

// What one axis can do over the horizon: for each reachable pattern (bit t: inside
// the band after step t + 1; bit kHorizon: resting outside it at the end), one
// acceleration sequence that makes it.
constexpr unsigned kPatterns = 1u << (F::kHorizon + 1);
struct Patterns {
  std::array<bool, kPatterns> reached{};
  std::array<std::array<int, F::kHorizon>, kPatterns> sequence{};
};

void explore(Axis s, int t, unsigned pattern, std::array<int, F::kHorizon>& seq, const Band& band, Patterns& out) {
  if (t == F::kHorizon) {
    if (band.restsOutside(s)) pattern |= 1u << F::kHorizon;
    if (!out.reached[pattern]) out.reached[pattern] = true, out.sequence[pattern] = seq;
    return;
  }
  for (int a = -2; a <= 2; ++a) {
    const Axis n = stepAxis(s, a, band.length);
    seq[static_cast<std::size_t>(t)] = a;
    explore(n, t + 1, pattern | (band.inside(n.p) ? 1u << t : 0u), seq, band, out);
  }
}

Patterns patterns(Axis s, const Band& band) {
  Patterns out;
  std::array<int, F::kHorizon> seq{};
  explore(s, 0, 0, seq, band, out);
  return out;
}

bool onRectangle(double x, double y) { return kXBand.inside(x) && kYBand.inside(y); }

// Some pair of axis patterns that never meets on the rectangle and ends with one
// axis at rest outside its band.
bool compatible(const Patterns& xs, const Patterns& ys, std::vector<int>* witness) {
  constexpr unsigned kSteps = (1u << F::kHorizon) - 1, kRest = 1u << F::kHorizon;
  for (unsigned px = 0; px < kPatterns; ++px) {
    if (!xs.reached[px]) continue;
    for (unsigned py = 0; py < kPatterns; ++py) {
      if (!ys.reached[py] || (px & py & kSteps) != 0 || !((px | py) & kRest)) continue;
      if (witness) {
        witness->clear();
        for (int t = 0; t < F::kHorizon; ++t) witness->push_back((xs.sequence[px][t] + 2) * 5 + (ys.sequence[py][t] + 2));
      }
      return true;
    }
  }
  return false;
}
}  // namespace

GoalReach2dState GoalReach2dFeasibility::step(const GoalReach2dState& s, int action) {
  const Axis x = stepAxis({s.x, s.vx}, static_cast<int>(C::accelX(action)), C::kWidth);
  const Axis y = stepAxis({s.y, s.vy}, static_cast<int>(C::accelY(action)), C::kHeight);
  return {x.p, y.p, x.v, y.v};
}

bool GoalReach2dFeasibility::feasible(const GoalReach2dState& s, std::vector<int>* witness) {
  if (onRectangle(s.x, s.y)) return false;
  return compatible(patterns({s.x, s.vx}, kXBand), patterns({s.y, s.vy}, kYBand), witness);
}

std::array<bool, 25> GoalReach2dFeasibility::feasibleActions(const GoalReach2dState& s) {
  // The 25 actions are 5 accelerations per axis: 5 + 5 axis searches, not 25.
  std::array<Axis, 5> xs, ys;
  std::array<Patterns, 5> px, py;
  for (int k = 0; k < 5; ++k) {
    xs[k] = stepAxis({s.x, s.vx}, k - 2, C::kWidth);
    ys[k] = stepAxis({s.y, s.vy}, k - 2, C::kHeight);
  }
  std::array<bool, 25> out{};
  if (onRectangle(s.x, s.y)) return out;  // on L the slope decides; in U the constraint is already broken
  for (int k = 0; k < 5; ++k) px[k] = patterns(xs[k], kXBand), py[k] = patterns(ys[k], kYBand);
  for (int a = 0; a < 25; ++a) {
    const int i = a / 5, j = a % 5;
    out[a] = !onRectangle(xs[i].p, ys[j].p) && compatible(px[i], py[j], nullptr);
  }
  return out;
}

}  // namespace cbtrl::envs
