#include "cbtrl/feasibility/feasibility_trainer.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace cbtrl::feasibility {

FeasibilityTrainer::FeasibilityTrainer(const analysis::ConvergenceAnalysis& analysis, int observations, int actions,
                                       const rl::FeasibilityConfig& config, std::uint64_t seed)
    : analysis_(analysis), store_(std::make_shared<rl::TransitionStore>(observations)), rng_(seed), actions_(actions) {
  for (const auto& node : analysis.progression()) {
    if (node.convergence.isTrue()) continue;  // nothing can leave C_i: no constraint
    constraints_.push_back(node.index);
    estimators_.emplace(node.index, std::make_unique<rl::FeasibilityEstimator>(observations, actions, config,
                                                                               seed + static_cast<std::uint64_t>(node.index)));
    datasets_.emplace(node.index, rl::FeasibilityDataset(store_));
    versions_[node.index] = 0;
  }
}

void FeasibilityTrainer::add(const rl::TransitionBatch& batch) {
  const std::string problem = batch.problem(store_->observations(), actions_, static_cast<int>(analysis_.progression().size()));
  if (!problem.empty()) throw std::invalid_argument("feasibility dataset: refused a batch: " + problem);
  for (int i = 0; i < batch.size(); ++i) {
    store_->add(batch.observation(i), batch.action[static_cast<std::size_t>(i)], batch.nextObservation(i), batch.terminated(i),
                batch.conditions[static_cast<std::size_t>(i)], batch.next_conditions[static_cast<std::size_t>(i)]);
  }
  const int first = store_->size() - batch.size();
  for (const int node : constraints_) {
    const auto& n = analysis_.progression()[static_cast<std::size_t>(node) - 1];
    auto& data = datasets_.at(node);
    for (int i = first; i < store_->size(); ++i) {
      const std::uint64_t x = store_->conditions(i);
      data.label(n.convergence(x) ? 1 : -1, n.convergence(store_->nextConditions(i)) ? 1 : -1, n.operating(x));
    }
  }
}

std::size_t FeasibilityTrainer::bytesPerTransition() const {
  // Two label bytes a constraint; the row indices of boundary and operating rows
  // (4 bytes each, only for the rows that are such) are not counted.
  return rl::TransitionStore::bytesPerTransition(store_->observations()) + 2 * constraints_.size();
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

nn::ParameterSnapshot FeasibilityTrainer::snapshot(int node) const { return estimator(node).snapshot(versions_.at(node)); }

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
