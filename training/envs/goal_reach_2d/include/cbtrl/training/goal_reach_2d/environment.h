#pragma once
// goal-reach-2d as training registers it: the environment, its figures, and the
// check of a run's estimator against its true feasibility.

#include "cbtrl/training/environments.h"

namespace cbtrl::training::goal_reach_2d {

EnvironmentEntry environmentEntry();

}  // namespace cbtrl::training::goal_reach_2d
