#include "cbtrl/training/goal_reach_2d/environment.h"

#include "cbtrl/envs/goal_reach_2d.h"
#include "cbtrl/training/evaluation.h"
#include "cbtrl/training/goal_reach_2d/estimator_check.h"
#include "cbtrl/training/goal_reach_2d/feasibility_view.h"
#include "cbtrl/training/goal_reach_2d/figures.h"
#include "cbtrl/training/run_setup.h"

namespace cbtrl::training::goal_reach_2d {

EnvironmentEntry environmentEntry() {
  EnvironmentEntry e;
  e.name = "goal_reach_2d";
  e.make = [] { return std::make_unique<envs::GoalReach2d>(); };
  e.evaluation_figure = [](const EvaluationFigure& f, const EvalResult& r) { writeTrajectories(f.path, r, f.title); };
  e.run_figures = [](const std::filesystem::path& plots, RunContext& run, const std::string& title) {
    if (!run.feasibility) return;
    for (const int node : run.feasibility->constraints()) {
      writeFeasibilityMap(plots / ("feasibility_node" + std::to_string(node) + ".png"), run, node,
                          title + ": LEARNED FEASIBILITY OF C_" + std::to_string(node));
    }
  };
  e.check_estimator = [](RunContext& run, int episodes, int states, std::uint64_t seed) {
    EstimatorCheckOptions o;
    o.episodes = episodes;
    o.states_per_region = states;
    o.seed = seed;
    const EstimatorCheck check = checkEstimator(run, o);
    return DiagnosticReport{toJson(check), toMarkdown(check)};
  };
  e.feasibility_map = feasibilityMap;
  e.feasibility_mask = feasibilityMask;
  return e;
}

}  // namespace cbtrl::training::goal_reach_2d
