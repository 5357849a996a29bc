#include "cbtrl/training/best_policy.h"

#include <stdexcept>

namespace cbtrl::training {

void BestPolicy::offer(const learner::ControllerLearner& learner, const feasibility::FeasibilityTrainer* feasibility,
                       const std::vector<int>& nodes, double success, long controller_steps) {
  if (success <= success_) return;
  if (!nodes.empty() && !feasibility)
    throw std::invalid_argument("BestPolicy::offer: estimator nodes without a feasibility trainer");
  networks_ = learner.snapshots();
  estimators_.clear();
  for (const int node : nodes) estimators_[node] = feasibility->snapshot(node);
  success_ = success;
  controller_steps_ = controller_steps;
}

bool BestPolicy::restorePolicy(learner::ControllerLearner& learner) const {
  if (networks_.empty()) return false;
  std::vector<nn::ParameterSnapshot> networks = networks_;
  for (auto& n : networks) n.version = learner.version() + 1;
  learner.load(networks);
  return true;
}

bool BestPolicy::restore(learner::ControllerLearner& learner, feasibility::FeasibilityTrainer* feasibility) const {
  if (networks_.empty()) return false;
  if (!estimators_.empty() && !feasibility)
    throw std::invalid_argument("BestPolicy::restore: kept estimators need a feasibility trainer");
  restorePolicy(learner);
  for (const auto& [node, snapshot] : estimators_) feasibility->loadAsNextVersion(node, snapshot);
  return true;
}

}  // namespace cbtrl::training
