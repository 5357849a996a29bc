#pragma once
// A goal-reach-2d run's learned feasibility estimator Q_Goal against the task's
// true feasibility (envs::GoalReach2dFeasibility): which actions the mask allows
// that are in fact doomed, which feasible ones it masks, and how often it has to
// fall back and with what. Measured at the states the run's own greedy evaluation
// visits, where the violations come from, and at uniform states near U and L.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cbtrl/training/run_setup.h"

namespace cbtrl::training::goal_reach_2d {

struct EstimatorCheckOptions {
  int episodes = 300;            ///< greedy evaluation episodes whose Goal states are checked
  int states_per_region = 1500;  ///< uniform states per region (velocity uniform in [-1.5, 1.5]^2)
  std::uint64_t seed = 20261213;
};

/// Counts over a set of states where the Goal node is active (off U and L).
struct MaskAccuracy {
  std::string name;  ///< "visited", or the region's name
  std::string description;
  long states = 0;
  long actions = 0, feasible = 0;            ///< state-action pairs, and those truly feasible
  long allowed = 0, allowed_infeasible = 0;  ///< what the mask allows (Q >= threshold), and of it what is doomed
  long masked_feasible = 0;                  ///< feasible actions the mask refuses
  long fallbacks = 0;                        ///< states where no action reached the threshold
  long savable_fallbacks = 0;                ///< ... of them, states with a feasible action
  long wrong_fallbacks = 0;                  ///< ... of those, where the fallback (largest Q) is doomed
};

struct EstimatorCheck {
  float threshold = 0;
  int episodes = 0;
  std::vector<MaskAccuracy> rows;  ///< "visited" first, then the regions
};

/// Throws std::runtime_error for a run that is not a goal-reach-2d CBTRL run with Q_Goal.
EstimatorCheck checkEstimator(RunContext& run, const EstimatorCheckOptions& options);
nlohmann::ordered_json toJson(const EstimatorCheck& check);
std::string toMarkdown(const EstimatorCheck& check);

}  // namespace cbtrl::training::goal_reach_2d
