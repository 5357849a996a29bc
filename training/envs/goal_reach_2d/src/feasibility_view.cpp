#include "cbtrl/training/goal_reach_2d/feasibility_view.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "cbtrl/envs/goal_reach_2d.h"
#include "cbtrl/nn/mlp.h"
#include "cbtrl/rl/feasibility_mask.h"
#include "cbtrl/training/run_setup.h"

namespace cbtrl::training::goal_reach_2d {

namespace {
using Json = nlohmann::ordered_json;
using GR = envs::GoalReach2dConstants;

// Four decimals are what a map or a mask cell shows; the JSON stays small.
double rounded(float v) { return std::round(static_cast<double>(v) * 1e4) / 1e4; }
}  // namespace

Json feasibilityMap(RunContext& run, int node, int columns, int rows) {
  const auto& est = run.feasibility->estimator(node);
  // Every cell centre in one batch (obs x cells, row-major over the grid): one
  // matrix product a layer instead of a forward pass a cell.
  nn::Matrix obs(4, columns * rows), q;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      const float raw[4] = {static_cast<float>((c + 0.5) / columns * GR::kWidth),
                            static_cast<float>((r + 0.5) / rows * GR::kHeight), 0, 0};
      envs::normaliseObservation(run.spec, raw, {obs.col(r * columns + c).data(), 4});
    }
  }
  est.qValues(obs, q);
  const Eigen::RowVectorXf v = q.colwise().maxCoeff();
  Json values = Json::array();
  for (Eigen::Index k = 0; k < v.size(); ++k) values.push_back(rounded(v[k]));
  Json j;
  j["x"] = {0.0, GR::kWidth};
  j["y"] = {0.0, GR::kHeight};
  j["velocity"] = {0.0, 0.0};
  j["min"] = rounded(v.minCoeff());
  j["max"] = rounded(v.maxCoeff());
  j["values"] = std::move(values);
  j["regions"] = {{{"name", "U (lava)"}, {"x", {GR::kUnsafeX0, GR::kUnsafeX1}}, {"y", {GR::kUnsafeY0, GR::kUnsafeY1}}},
                  {{"name", "L (slope)"}, {"x", {GR::kSlopeX0, GR::kSlopeX1}}, {"y", {GR::kSlopeY0, GR::kSlopeY1}}}};
  j["goal"] = {{"x", GR::kGoalX}, {"y", GR::kGoalY}, {"radius", GR::kGoalRadius}};
  return j;
}

Json feasibilityMask(RunContext& run, int node, std::span<const double> state) {
  if (state.size() != 4)
    throw std::invalid_argument("a goal_reach_2d state is x, y, vx, vy: 4 numbers, not " + std::to_string(state.size()));
  for (const double v : state) {
    if (!std::isfinite(v)) throw std::invalid_argument("a state value is not finite");
  }
  if (state[0] < 0 || state[0] > GR::kWidth || state[1] < 0 || state[1] > GR::kHeight) {
    throw std::invalid_argument("the state is off the arena (0..20 x 0..10 m)");
  }
  if (std::abs(state[2]) > GR::kMaxSpeed || std::abs(state[3]) > GR::kMaxSpeed) {
    throw std::invalid_argument("a velocity beyond the task's 1.5 m/s");
  }
  const envs::EnvSpec& spec = run.spec;
  std::vector<float> obs(4), q(static_cast<std::size_t>(spec.actions));
  const float raw[4] = {static_cast<float>(state[0]), static_cast<float>(state[1]), static_cast<float>(state[2]),
                        static_cast<float>(state[3])};
  envs::normaliseObservation(spec, raw, obs);
  run.feasibility->estimator(node).qValues(obs, q);
  std::vector<std::uint64_t> bits((q.size() + 63) / 64);
  const rl::MaskOutcome outcome = rl::feasibilityMask(q, maskThresholdOf(run, node), bits);
  Json actions = Json::array();
  for (std::size_t a = 0; a < q.size(); ++a) {
    actions.push_back({{"action", a},
                       {"ax", static_cast<int>(GR::accelX(static_cast<int>(a)))},
                       {"ay", static_cast<int>(GR::accelY(static_cast<int>(a)))},
                       {"q", rounded(q[a])},
                       {"allowed", ((bits[a / 64] >> (a % 64)) & 1U) != 0}});
  }
  Json j;
  j["allowed"] = outcome.allowed;
  j["fallback"] = outcome.fallback;  // nothing reached the threshold: the actor allows the largest Q
  j["actions"] = std::move(actions);
  return j;
}

}  // namespace cbtrl::training::goal_reach_2d
