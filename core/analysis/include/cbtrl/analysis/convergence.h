#pragma once
// Convergence analysis of a behaviour tree (Ogren & Sprague 2022; Rietz et al.):
// success/failure/running regions of every node, influence regions I_i, operating
// regions Omega_i = I_i & R_i, the goal region S_0 (root success), and the
// convergence sets C_i = (OR_{j>=i} Omega_j) | S_0 in the intended progression order.

#include <span>
#include <string>
#include <vector>

#include "cbtrl/analysis/boolean_function.h"
#include "cbtrl/bt/tree.h"

namespace cbtrl::analysis {

/// What a node returns where it is ticked, and where it is ticked.
struct NodeRegions {
  BooleanFunction success;    ///< S: ticked at x, the node returns Success
  BooleanFunction failure;    ///< F
  BooleanFunction running;    ///< R
  BooleanFunction influence;  ///< I: the node is ticked at x
};

struct ActionNode {
  int index = 0;           ///< 1-based position in the progression order
  int action = -1;         ///< index into Tree::actions()
  int node = -1;           ///< index into Tree::nodes()
  std::string name;        ///< unique display name (see actionDisplayNames)
  std::string controller;  ///< controller ID; several nodes may share one
  BooleanFunction influence;
  BooleanFunction operating;    ///< Omega_i
  BooleanFunction convergence;  ///< C_i
};

class ConvergenceAnalysis {
 public:
  /// Uses the tree's declared progression if it has one, else the default order.
  explicit ConvergenceAnalysis(bt::Tree tree);
  /// Uses the given order of action display names (an empty list: as above).
  ConvergenceAnalysis(bt::Tree tree, std::span<const std::string> progression);

  const bt::Tree& tree() const { return tree_; }
  /// Action nodes in progression order: progression()[i-1] has index i.
  const std::vector<ActionNode>& progression() const { return actions_; }
  /// Their names, in progression order.
  std::vector<std::string> progressionNames() const {
    std::vector<std::string> names;
    for (const auto& n : actions_) names.push_back(n.name);
    return names;
  }
  /// The action node of Tree::actions()[action].
  const ActionNode& ofAction(int action) const;
  const NodeRegions& regions(int node) const { return regions_.at(node); }
  /// S_0: where the root returns Success.
  const BooleanFunction& goalRegion() const { return goal_; }

  /// The action node running at x (by a memory-less tick), or nullptr.
  const ActionNode* activeAt(bt::Valuation x) const;
  /// Its 1-based progression index, 0 when no action runs.
  int activeIndex(bt::Valuation x) const;
  /// l_i(x) = +1 if x is in C_i, else -1 (i is 1-based).
  int label(int index, bt::Valuation x) const;

  /// Formula text of a region over the tree's condition IDs.
  std::string format(const BooleanFunction& region) const;

 private:
  void analyse(int node, const BooleanFunction& influence);
  BooleanFunction regionOf(const bt::Expression& expression) const;

  bt::Tree tree_;
  int n_ = 0;
  std::vector<NodeRegions> regions_;
  std::vector<ActionNode> actions_;
  std::vector<int> index_of_action_;  // Tree::actions() index -> 0-based progression position
  BooleanFunction goal_;
};

}  // namespace cbtrl::analysis
