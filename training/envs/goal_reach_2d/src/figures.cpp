// goal-reach-2d's figures: the recorded evaluation trajectories over the arena,
// and the learned state feasibility V = max_u Q with the mask at one state.
#include "cbtrl/training/goal_reach_2d/figures.h"

#include <algorithm>
#include <cmath>

#include "cbtrl/envs/goal_reach_2d.h"
#include "cbtrl/report/canvas.h"
#include "cbtrl/report/line_plot.h"
#include "cbtrl/rl/feasibility_mask.h"
#include "cbtrl/training/evaluation.h"

namespace cbtrl::training::goal_reach_2d {

using report::Canvas;
using report::Color;
using GR = envs::GoalReach2dConstants;

namespace {
const Color kInk{40, 40, 40};

// The arena with U, L and G, scaled into the frame.
void drawArena(Canvas& c, const report::Frame& f, bool fill_regions) {
  const Color lava{250, 200, 190}, slope{255, 230, 170}, goal{190, 235, 200};
  if (fill_regions) {
    c.fillRect(static_cast<int>(f.px(GR::kUnsafeX0)), static_cast<int>(f.py(GR::kUnsafeY1)),
               static_cast<int>(f.px(GR::kUnsafeX1)), static_cast<int>(f.py(GR::kUnsafeY0)), lava);
    c.fillRect(static_cast<int>(f.px(GR::kSlopeX0)), static_cast<int>(f.py(GR::kSlopeY1)), static_cast<int>(f.px(GR::kSlopeX1)),
               static_cast<int>(f.py(GR::kSlopeY0)), slope);
    c.fillCircle(f.px(GR::kGoalX), f.py(GR::kGoalY), (f.px(GR::kGoalRadius) - f.px(0)), goal);
  }
  c.rect(static_cast<int>(f.px(GR::kUnsafeX0)), static_cast<int>(f.py(GR::kUnsafeY1)), static_cast<int>(f.px(GR::kUnsafeX1)),
         static_cast<int>(f.py(GR::kUnsafeY0)), {202, 0, 32});
  c.rect(static_cast<int>(f.px(GR::kSlopeX0)), static_cast<int>(f.py(GR::kSlopeY1)), static_cast<int>(f.px(GR::kSlopeX1)),
         static_cast<int>(f.py(GR::kSlopeY0)), {200, 140, 0});
  c.circle(f.px(GR::kGoalX), f.py(GR::kGoalY), f.px(GR::kGoalRadius) - f.px(0), {0, 140, 60});
  c.text(static_cast<int>(f.px(13.2)), static_cast<int>(f.py(5.3)), "U (LAVA)", {202, 0, 32});
  c.text(static_cast<int>(f.px(4.2)), static_cast<int>(f.py(5.3)), "L (SLOPE)", {160, 110, 0});
  c.text(static_cast<int>(f.px(9.6)), static_cast<int>(f.py(9.2)), "G", {0, 120, 50});
}
}  // namespace

void writeTrajectories(const std::filesystem::path& path, const EvalResult& result, const std::string& title) {
  Canvas c(840, 470);
  const report::Frame f{60, 40, 820, 420, 0, GR::kWidth, 0, GR::kHeight};
  drawArena(c, f, true);
  report::drawAxes(c, f, "X (M)", "Y (M)");
  c.text(f.left, 14, title, kInk, 2);
  for (std::size_t e = 0; e < result.trajectories.size(); ++e) {
    const auto& t = result.trajectories[e].trajectory;  // (x, y, vx, vy, node) per state
    for (std::size_t i = 5; i + 4 < t.size(); i += 5) {
      const Color col = t[i - 1] == 1 ? report::paletteColor(1) : report::paletteColor(0);  // Safety orange, Goal blue
      c.line(f.px(t[i - 5]), f.py(t[i - 4]), f.px(t[i]), f.py(t[i + 1]), col, 2);
    }
    if (t.size() >= 5) c.fillCircle(f.px(t[0]), f.py(t[1]), 3, kInk);
  }
  c.fillRect(f.right - 250, f.top + 8, f.right - 236, f.top + 14, report::paletteColor(0));
  c.text(f.right - 230, f.top + 8, "GOAL CONTROLLER ACTS", kInk);
  c.fillRect(f.right - 250, f.top + 20, f.right - 236, f.top + 26, report::paletteColor(1));
  c.text(f.right - 230, f.top + 20, "SAFETY CONTROLLER ACTS", kInk);
  c.writePng(path);
}

void writeFeasibilityMap(const std::filesystem::path& path, RunContext& run, int node, const std::string& title) {
  if (!run.feasibility || !run.feasibility->hasEstimator(node)) return;
  const auto& est = run.feasibility->estimator(node);
  const auto& spec = run.spec;
  Canvas c(1100, 470);
  const report::Frame f{60, 40, 820, 420, 0, GR::kWidth, 0, GR::kHeight};
  std::vector<float> obs(4), q(spec.actions);
  const auto normalise = [&](double x, double y, double vx, double vy) {
    const float raw[4] = {static_cast<float>(x), static_cast<float>(y), static_cast<float>(vx), static_cast<float>(vy)};
    envs::normaliseObservation(spec, raw, obs);
  };
  for (int py = f.top; py <= f.bottom; ++py) {
    for (int px = f.left; px <= f.right; ++px) {
      const double x = f.x0 + (px - f.left + 0.5) / (f.right - f.left) * (f.x1 - f.x0);
      const double y = f.y1 - (py - f.top + 0.5) / (f.bottom - f.top) * (f.y1 - f.y0);
      normalise(x, y, 0, 0);
      est.qValues(obs, q);
      const float v = *std::max_element(q.begin(), q.end());
      c.pixel(px, py, report::divergingColor(v));
    }
  }
  drawArena(c, f, false);
  report::drawAxes(c, f, "X (M)", "Y (M)");
  c.text(f.left, 14, title, kInk, 2);
  // The mask at one state just below U, moving up: a 5 x 5 grid of accelerations.
  const double sx = 14, sy = 2.6, svx = 0, svy = 1.0;
  normalise(sx, sy, svx, svy);
  est.qValues(obs, q);
  std::vector<std::uint64_t> mask((spec.actions + 63) / 64);
  rl::feasibilityMask(q, maskThresholdOf(run, node), mask);
  c.fillCircle(f.px(sx), f.py(sy), 4, kInk);
  c.line(f.px(sx), f.py(sy), f.px(sx), f.py(sy + 0.6), kInk, 2);
  const int gx = 880, gy = 150, cell = 36;
  c.text(gx - 10, gy - 60, "MASK AT X=14, Y=2.6", kInk);
  c.text(gx - 10, gy - 48, "V=(0, 1): ACCELERATION", kInk);
  c.text(gx - 10, gy - 36, "GRID, AX RIGHT, AY UP", kInk);
  for (int a = 0; a < spec.actions && a < 25; ++a) {
    const int ax = a / 5, ay = a % 5;  // a / 5 - 2, a % 5 - 2
    const bool allowed = (mask[0] >> a) & 1U;
    const int x0 = gx + ax * cell, y0 = gy + (4 - ay) * cell;
    c.fillRect(x0, y0, x0 + cell - 3, y0 + cell - 3, allowed ? Color{120, 200, 140} : Color{230, 120, 110});
    c.text(x0 + 4, y0 + 14, report::tickLabel(q[a]).substr(0, 5), kInk);
  }
  c.text(gx - 10, gy + 5 * cell + 8, "GREEN: ALLOWED (Q >= " + report::tickLabel(maskThresholdOf(run, node)) + ")", kInk);
  c.text(gx - 10, gy + 5 * cell + 20, "COLOUR MAP: MAX_U Q, RED < 0 < BLUE", kInk);
  c.writePng(path);
}

}  // namespace cbtrl::training::goal_reach_2d
