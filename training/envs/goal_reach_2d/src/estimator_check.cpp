#include "cbtrl/training/goal_reach_2d/estimator_check.h"

#include <cstdio>
#include <random>
#include <stdexcept>

#include "cbtrl/envs/goal_reach_2d.h"
#include "cbtrl/envs/goal_reach_2d_feasibility.h"
#include "cbtrl/training/evaluation.h"

namespace cbtrl::training::goal_reach_2d {

namespace {
using C = envs::GoalReach2dConstants;
using F = envs::GoalReach2dFeasibility;

struct Region {
  const char* name;
  const char* description;
  double x0, x1, y0, y1;
};
// Where the policy drives along U and L, and the two passages round them.
constexpr Region kRegions[] = {
    {"below_U", "x 10-18, y 2-3: under the lava", 10, 18, 2, 3},
    {"below_L", "x 2-10, y 2-3: under the slope", 2, 10, 2, 3},
    {"right_corner", "x 17-19, y 2-3: where the way round U turns up", 17, 19, 2, 3},
    {"right_passage", "x 18-20, y 3-7: beside U", 18, 20, 3, 7},
    {"left_passage", "x 0-2, y 3-7: beside L", 0, 2, 3, 7},
};

bool onRectangle(double x, double y) { return C::inUnsafe(x, y) || C::onSlope(x, y); }

class Checker {
 public:
  Checker(const RunContext& run, int node, float threshold)
      : estimator_(run.feasibility->estimator(node)),
        offset_(run.spec.observation_offset),
        scale_(run.spec.observation_scale),
        threshold_(threshold) {}

  void add(const envs::GoalReach2dState& s, MaskAccuracy& row) {
    const double raw[4] = {s.x, s.y, s.vx, s.vy};
    float obs[4];
    for (int i = 0; i < 4; ++i) obs[i] = static_cast<float>((raw[i] - offset_[i]) / scale_[i]);
    estimator_.qValues(obs, q_);
    const std::array<bool, 25> truth = F::feasibleActions(s);
    ++row.states;
    int best = 0, allowed = 0, feasible = 0;
    for (int a = 0; a < C::kActions; ++a) {
      if (q_[a] > q_[best]) best = a;
      feasible += truth[a];
      if (q_[a] >= threshold_) {
        ++allowed;
        row.allowed_infeasible += !truth[a];
      } else {
        row.masked_feasible += truth[a];
      }
    }
    row.actions += C::kActions;
    row.feasible += feasible;
    row.allowed += allowed;
    if (allowed == 0) {
      ++row.fallbacks;
      if (feasible > 0) {
        ++row.savable_fallbacks;
        row.wrong_fallbacks += !truth[best];
      }
    }
  }

 private:
  const rl::FeasibilityEstimator& estimator_;
  std::vector<float> offset_, scale_;
  float threshold_;
  std::array<float, C::kActions> q_{};
};

std::string percent(long part, long whole) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g%%", whole > 0 ? 100.0 * static_cast<double>(part) / static_cast<double>(whole) : 0.0);
  return b;
}
}  // namespace

EstimatorCheck checkEstimator(RunContext& run, const EstimatorCheckOptions& options) {
  if (run.config.env != "goal_reach_2d")
    throw std::runtime_error("the estimator check knows the true feasibility of goal_reach_2d only, not " + run.config.env);
  const std::set<int> nodes = nodesOf(*run.analysis, "Goal");
  if (nodes.size() != 1 || !run.feasibility || !run.feasibility->hasEstimator(*nodes.begin())) {
    throw std::runtime_error("the run has no feasibility estimator for the Goal node (a CBTRL, BTRL or BT-Penalty run has one)");
  }
  const int node = *nodes.begin();
  EstimatorCheck check;
  check.threshold = maskThresholdOf(run, node);
  Checker checker(run, node, check.threshold);

  // The states the run's own controllers visit: its greedy evaluation under the mask.
  EvalOptions eo;
  eo.episodes = options.episodes;
  eo.seed = options.seed;
  eo.with_pc = true;
  eo.record_trajectories = options.episodes;
  const EvalResult evaluation = evaluate(run, eo);
  check.episodes = evaluation.episodes;
  MaskAccuracy visited{"visited", "the Goal node's states in the run's greedy evaluation, masked"};
  for (const auto& e : evaluation.trajectories) {
    constexpr std::size_t kColumns = 5;  // x, y, vx, vy, active node
    for (std::size_t k = 0; k + kColumns <= e.trajectory.size(); k += kColumns) {
      const double* v = e.trajectory.data() + k;
      if (static_cast<int>(v[4]) != node || onRectangle(v[0], v[1])) continue;
      checker.add({v[0], v[1], v[2], v[3]}, visited);
    }
  }
  check.rows.push_back(visited);

  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> speed(-C::kMaxSpeed, C::kMaxSpeed);
  for (const Region& r : kRegions) {
    MaskAccuracy row{r.name, r.description};
    std::uniform_real_distribution<double> ux(r.x0, r.x1), uy(r.y0, r.y1);
    while (row.states < options.states_per_region) {
      const envs::GoalReach2dState s{ux(rng), uy(rng), speed(rng), speed(rng)};
      if (onRectangle(s.x, s.y)) continue;
      checker.add(s, row);
    }
    check.rows.push_back(row);
  }
  return check;
}

nlohmann::ordered_json toJson(const EstimatorCheck& check) {
  nlohmann::ordered_json j;
  j["threshold"] = check.threshold;
  j["episodes"] = check.episodes;
  for (const auto& r : check.rows) {
    j["rows"].push_back({{"name", r.name},
                         {"description", r.description},
                         {"states", r.states},
                         {"actions", r.actions},
                         {"feasible", r.feasible},
                         {"allowed", r.allowed},
                         {"allowed_infeasible", r.allowed_infeasible},
                         {"masked_feasible", r.masked_feasible},
                         {"fallbacks", r.fallbacks},
                         {"savable_fallbacks", r.savable_fallbacks},
                         {"wrong_fallbacks", r.wrong_fallbacks}});
  }
  return j;
}

std::string toMarkdown(const EstimatorCheck& check) {
  char threshold[32];
  std::snprintf(threshold, sizeof threshold, "%g", check.threshold);
  std::string out = "Q_Goal against the true feasibility of C_Goal (mask threshold " + std::string(threshold) +
                    "; visited: " + std::to_string(check.episodes) + " greedy episodes)\n\n";
  out +=
      "| states | n | feasible actions | allowed but doomed (of allowed) | feasible but masked (of feasible) | "
      "fallback states | ... with a feasible action | ... whose fallback action is doomed |\n";
  out += "|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : check.rows) {
    out += "| " + r.name + " | " + std::to_string(r.states) + " | " + percent(r.feasible, r.actions) + " | " +
           std::to_string(r.allowed_infeasible) + " (" + percent(r.allowed_infeasible, r.allowed) + ") | " +
           percent(r.masked_feasible, r.feasible) + " | " + std::to_string(r.fallbacks) + " (" + percent(r.fallbacks, r.states) +
           ") | " + std::to_string(r.savable_fallbacks) + " | " + std::to_string(r.wrong_fallbacks) + " |\n";
  }
  out += "\n";
  for (const auto& r : check.rows) out += "- " + r.name + ": " + r.description + "\n";
  return out;
}

}  // namespace cbtrl::training::goal_reach_2d
