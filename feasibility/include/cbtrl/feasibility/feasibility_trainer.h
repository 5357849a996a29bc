#pragma once
// Keeps the dataset of all transitions so far and trains one feasibility
// estimator Q_i per action node whose convergence set C_i is not everything,
// with labels l_i computed from the condition bits each transition carries.
// Each estimator is versioned; actors mask with the newest version they have.

#include <cstdint>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "cbtrl/analysis/convergence.h"
#include "cbtrl/nn/parameter_snapshot.h"
#include "cbtrl/rl/feasibility.h"
#include "cbtrl/rl/transition_batch.h"

namespace cbtrl::feasibility {

class FeasibilityTrainer {
 public:
  FeasibilityTrainer(const analysis::ConvergenceAnalysis& analysis, int observations, int actions,
                     const rl::FeasibilityConfig& config, std::uint64_t seed);

  /// 1-based node indices that have an estimator (C_i is not the whole space).
  const std::vector<int>& constraints() const { return constraints_; }
  bool hasEstimator(int node) const { return estimators_.count(node) > 0; }

  /// Appends every transition of the batch to the shared store, labelled for every
  /// constraint from its condition bits. Throws std::invalid_argument naming what is
  /// wrong with a batch that does not fit (TransitionBatch::problem); nothing is
  /// added then.
  void add(const rl::TransitionBatch& batch);
  rl::FeasibilityStats train(int node, int updates);
  /// Node `node`'s labels over the shared store.
  const rl::FeasibilityDataset& dataset(int node) const { return datasets_.at(node); }

  const rl::FeasibilityEstimator& estimator(int node) const;
  rl::FeasibilityEstimator& estimator(int node);
  std::uint64_t version(int node) const { return versions_.at(node); }
  long datasetSize() const { return store_->size(); }
  /// Bytes the dataset holds per transition: the shared store's plus 2 label bytes a constraint.
  std::size_t bytesPerTransition() const;

  nn::ParameterSnapshot snapshot(int node) const;
  void load(int node, const nn::ParameterSnapshot& snapshot);
  /// Loads the parameters as the node's next version, whatever version they had
  /// (an earlier one put back): versions only advance, so every copy takes them.
  /// Returns that version.
  std::uint64_t loadAsNextVersion(int node, nn::ParameterSnapshot snapshot);
  /// The node's next versions come after `version` (a restarted trainer goes on
  /// from the newest one its predecessor published); a higher own version stays.
  void continueVersionsAfter(int node, std::uint64_t version);

 private:
  const analysis::ConvergenceAnalysis& analysis_;
  std::vector<int> constraints_;
  std::map<int, std::unique_ptr<rl::FeasibilityEstimator>> estimators_;
  std::shared_ptr<rl::TransitionStore> store_;  // every constraint's transitions, once
  std::map<int, rl::FeasibilityDataset> datasets_;
  std::map<int, std::uint64_t> versions_;
  std::mt19937_64 rng_;
  int actions_;
};

}  // namespace cbtrl::feasibility
