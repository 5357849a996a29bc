#pragma once
// The PNG figures of any run: learning curves, and the paper's training figure
// across methods. Each environment's own figures are its EnvironmentEntry's.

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

}  // namespace cbtrl::training
