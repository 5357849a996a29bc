#include "cbtrl/feasibility/feasibility_trainer.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace cbtrl::feasibility {

FeasibilityTrainer::FeasibilityTrainer(const analysis::ConvergenceAnalysis& analysis, int observations, int actions,
                                       const rl::FeasibilityConfig& config, std::uint64_t seed)
    : analysis_(analysis), rng_(seed) {
  for (const auto& node : analysis.progression()) {
    if (node.convergence.isTrue()) continue;  // nothing can leave C_i: no constraint
    constraints_.push_back(node.index);
    estimators_.emplace(node.index, std::make_unique<rl::FeasibilityEstimator>(observations, actions, config,
                                                                               seed + static_cast<std::uint64_t>(node.index)));
    datasets_.emplace(node.index, rl::FeasibilityDataset(observations));
    versions_[node.index] = 0;
  }
}

void FeasibilityTrainer::add(const rl::TransitionBatch& batch) {
  for (const int node : constraints_) {
    const auto& c = analysis_.progression()[node - 1].convergence;
    auto& data = datasets_.at(node);
    for (int i = 0; i < batch.size(); ++i) {
      data.add(batch.observation(i), batch.action[i], batch.nextObservation(i), c(batch.conditions[i]) ? 1 : -1,
               c(batch.next_conditions[i]) ? 1 : -1, batch.terminated(i));
    }
  }
  dataset_size_ += batch.size();
}

rl::FeasibilityStats FeasibilityTrainer::train(int node, int updates) {
  auto stats = estimator(node).train(datasets_.at(node), updates, rng_);
  if (stats.updates > 0) ++versions_[node];
  return stats;
}

const rl::FeasibilityEstimator& FeasibilityTrainer::estimator(int node) const {
  const auto it = estimators_.find(node);
  if (it == estimators_.end()) throw std::out_of_range("no feasibility estimator for node " + std::to_string(node));
  return *it->second;
}

rl::FeasibilityEstimator& FeasibilityTrainer::estimator(int node) {
  return const_cast<rl::FeasibilityEstimator&>(static_cast<const FeasibilityTrainer&>(*this).estimator(node));
}

nn::ParameterSnapshot FeasibilityTrainer::snapshot(int node) const {
  return estimator(node).snapshot(versions_.at(node));
}

void FeasibilityTrainer::load(int node, const nn::ParameterSnapshot& snapshot) {
  estimator(node).load(snapshot);
  versions_[node] = snapshot.version;
}

void FeasibilityTrainer::continueVersionsAfter(int node, std::uint64_t version) {
  std::uint64_t& v = versions_.at(node);
  v = std::max(v, version);
}

std::uint64_t FeasibilityTrainer::loadAsNextVersion(int node, nn::ParameterSnapshot snapshot) {
  snapshot.version = version(node) + 1;
  load(node, snapshot);
  return snapshot.version;
}

}  // namespace cbtrl::feasibility
