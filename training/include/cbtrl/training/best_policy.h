#pragma once
// A stage's best policy by its periodic evaluations, kept in memory and put back
// when the stage ends (evaluation.keep_best; Stable-Baselines3's EvalCallback keeps
// its best model the same way). A greedy DQN policy can reach the target and swing
// away from it again before the budget ends; the final evaluation then measures
// the policy that was best, over many more episodes than the periodic ones. The
// estimators that masked it are kept with it: the policy with a newer mask is a
// controller nobody evaluated (measured: 80 violating evaluation steps on one
// goal-reach-2d seed where the kept pair has none).

#include <map>
#include <vector>

#include "cbtrl/feasibility/feasibility_trainer.h"
#include "cbtrl/learner/controller_learner.h"
#include "cbtrl/nn/parameter_snapshot.h"

namespace cbtrl::training {

class BestPolicy {
 public:
  /// After a periodic evaluation of `learner`'s current policy masked by the
  /// estimators of `nodes` (in `feasibility`, which may be null without nodes):
  /// keeps all their networks if `success` is above every earlier one of the stage
  /// (the first best is kept on ties).
  void offer(const learner::ControllerLearner& learner, const feasibility::FeasibilityTrainer* feasibility,
             const std::vector<int>& nodes, double success, long controller_steps);
  /// Loads the kept networks back, each as its next version (versions only
  /// advance, so every copy takes them); false, and nothing changes, if none was kept.
  bool restore(learner::ControllerLearner& learner, feasibility::FeasibilityTrainer* feasibility) const;
  /// The policy part of restore(): a distributed learner hands the estimators
  /// back to the feasibility trainer instead, which owns their versions.
  bool restorePolicy(learner::ControllerLearner& learner) const;
  /// The kept estimators by node (their versions as they were when kept).
  const std::map<int, nn::ParameterSnapshot>& estimators() const { return estimators_; }
  double success() const { return success_; }
  long controllerSteps() const { return controller_steps_; }

 private:
  std::vector<nn::ParameterSnapshot> networks_;
  std::map<int, nn::ParameterSnapshot> estimators_;  // by node
  double success_ = -1;
  long controller_steps_ = -1;
};

}  // namespace cbtrl::training
