#pragma once
// The PNG figures of a run: learning curves, evaluation trajectories and, for
// goal-reach-2d, the learned state feasibility V = max_u Q over the arena.

#include <filesystem>
#include <string>
#include <vector>

#include "cbtrl/training/evaluation.h"

namespace cbtrl::training {

/// One row of the learning curves of a stage.
struct CurvePoint {
  long controller_steps = 0;
  double episode_return = 0;  ///< NaN: no episode finished
  double eval_success = -1;   ///< -1: no evaluation at this point
  long violations = 0;        ///< cumulative, during this stage
};

struct StageCurve {
  std::string controller;  ///< the stage's name (stageName): the legend
  std::vector<CurvePoint> points;
};

/// dir/return.png, dir/success.png, dir/violations.png: per stage, over its steps.
void writeLearningCurves(const std::filesystem::path& dir, const std::vector<StageCurve>& stages, const std::string& title);
/// plots/trajectories.png: recorded evaluation episodes over the arena (goal-reach-2d).
void writeTrajectories(const std::filesystem::path& path, const EvalResult& result, const std::string& title);
/// The warehouse from above: the layout (evaluation layout or training layout),
/// the forklift's route, and each recorded episode's path coloured by the acting
/// node (node_names: the progression, 1-based nodes).
void writeWarehouseTrajectories(const std::filesystem::path& path, const EvalResult& result, bool evaluation_layout,
                                const std::vector<std::string>& node_names, const std::string& title);
/// The paper's training figure: for each stage, the success rate of the training
/// episodes and the cumulative violations against the controller's steps, one line
/// per method (the mean over its runs). `runs` maps a method to its run
/// directories (each with metrics.csv); stage k is named stage_names[k] (a name's
/// '/' becomes '-' in the file: DIR/Move-MoveToItem_success.png,
/// DIR/Move-MoveToItem_violations.png). Throws std::runtime_error naming a file it
/// cannot read.
void writeMethodComparison(const std::filesystem::path& dir,
                           const std::vector<std::pair<std::string, std::vector<std::filesystem::path>>>& runs,
                           const std::vector<std::string>& stage_names);
/// plots/feasibility.png: V_node(x, y, 0, 0) = max_u Q over the arena, and the mask
/// at one state (goal-reach-2d).
void writeFeasibilityMap(const std::filesystem::path& path, RunContext& run, int node, const std::string& title);

}  // namespace cbtrl::training
