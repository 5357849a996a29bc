#include "cbtrl/analysis/convergence.h"

#include <stdexcept>

#include "cbtrl/analysis/progression.h"

namespace cbtrl::analysis {

ConvergenceAnalysis::ConvergenceAnalysis(bt::Tree tree) : ConvergenceAnalysis(std::move(tree), {}) {}

ConvergenceAnalysis::ConvergenceAnalysis(bt::Tree tree, std::span<const std::string> progression)
    : tree_(std::move(tree)), n_(static_cast<int>(tree_.conditions().size())) {
  if (n_ > BooleanFunction::kMaxVariables) {
    throw std::runtime_error("tree '" + tree_.name() + "' (" + tree_.source() + ") uses " + std::to_string(n_) +
                             " conditions; the convergence analysis supports at most " +
                             std::to_string(BooleanFunction::kMaxVariables));
  }
  regions_.resize(tree_.nodes().size());
  analyse(0, BooleanFunction(n_, true));
  goal_ = regions_[0].success;

  std::vector<int> order;
  if (!progression.empty()) {
    order = progressionFromNames(tree_, progression);
  } else if (!tree_.declaredProgression().empty()) {
    order = progressionFromNames(tree_, tree_.declaredProgression());
  } else {
    order = defaultProgression(tree_);
  }

  const std::vector<std::string> names = actionDisplayNames(tree_);
  index_of_action_.assign(tree_.actions().size(), -1);
  for (const int action : order) {
    ActionNode a;
    a.index = static_cast<int>(actions_.size()) + 1;
    a.action = action;
    a.node = tree_.actions()[action];
    a.name = names[action];
    a.controller = tree_.node(a.node).id;
    a.influence = regions_[a.node].influence;
    a.operating = regions_[a.node].influence & regions_[a.node].running;
    index_of_action_[action] = static_cast<int>(actions_.size());
    actions_.push_back(std::move(a));
  }
  // C_i = Omega_i | Omega_{i+1} | ... | S_0, accumulated from the last action back.
  BooleanFunction tail = goal_;
  for (auto it = actions_.rbegin(); it != actions_.rend(); ++it) {
    tail |= it->operating;
    it->convergence = tail;
  }
}

BooleanFunction ConvergenceAnalysis::regionOf(const bt::Expression& expression) const {
  const BooleanFunction t(n_, true);
  const BooleanFunction f(n_, false);
  return expression.fold<BooleanFunction>(
      t, f, [&](int k) { return BooleanFunction::variable(n_, k); }, [](const BooleanFunction& a) { return ~a; },
      [](const BooleanFunction& a, const BooleanFunction& b) { return a & b; },
      [](const BooleanFunction& a, const BooleanFunction& b) { return a | b; });
}

// Regions of a node and its subtree. S, F and R say what the node returns if it
// is ticked at x; `influence` says where it is ticked (the paper's Definition:
// the root everywhere, a first child where its parent is, a later child of a
// Sequence where its left sibling is ticked and succeeds, of a Fallback where it
// is ticked and fails).
void ConvergenceAnalysis::analyse(int index, const BooleanFunction& influence) {
  const bt::Node& node = tree_.node(index);
  const BooleanFunction none(n_, false);
  const BooleanFunction all(n_, true);

  // `_failureIf` is checked first, then `_successIf`; the body runs only where neither holds.
  const BooleanFunction fail_pre = node.failure_if.empty() ? none : regionOf(node.failure_if);
  const BooleanFunction succ_pre = node.success_if.empty() ? none : (~fail_pre & regionOf(node.success_if));
  const BooleanFunction body = ~fail_pre & ~succ_pre;
  const BooleanFunction body_influence = influence & body;

  BooleanFunction s = none, f = none, r = none;
  switch (node.kind) {
    case bt::NodeKind::Sequence:
    case bt::NodeKind::ReactiveSequence:
    case bt::NodeKind::Fallback:
    case bt::NodeKind::ReactiveFallback: {
      // The child's "continue" outcome: Success in a Sequence, Failure in a Fallback.
      const bool sequence = bt::isSequence(node.kind);
      BooleanFunction reach = all;  // where every earlier child returned "continue"
      BooleanFunction child_influence = body_influence;
      for (const int child : node.children) {
        analyse(child, child_influence);
        const NodeRegions& c = regions_[child];
        const BooleanFunction& go_on = sequence ? c.success : c.failure;
        const BooleanFunction& stop = sequence ? c.failure : c.success;
        (sequence ? f : s) |= reach & stop;
        r |= reach & c.running;
        reach &= go_on;
        child_influence &= go_on;
      }
      (sequence ? s : f) = reach;
      break;
    }
    case bt::NodeKind::Inverter:
    case bt::NodeKind::ForceSuccess:
    case bt::NodeKind::ForceFailure:
    case bt::NodeKind::SubTree: {
      analyse(node.children[0], body_influence);
      const NodeRegions& c = regions_[node.children[0]];
      r = c.running;
      if (node.kind == bt::NodeKind::Inverter) {
        s = c.failure;
        f = c.success;
      } else if (node.kind == bt::NodeKind::ForceSuccess) {
        s = c.success | c.failure;
      } else if (node.kind == bt::NodeKind::ForceFailure) {
        f = c.success | c.failure;
      } else {
        s = c.success;
        f = c.failure;
      }
      break;
    }
    case bt::NodeKind::AlwaysSuccess:
      s = all;
      break;
    case bt::NodeKind::AlwaysFailure:
      f = all;
      break;
    case bt::NodeKind::Condition:
      s = BooleanFunction::variable(n_, node.condition);
      f = ~s;
      break;
    case bt::NodeKind::Action:
      // Without expressions, a controller runs wherever it is ticked.
      r = all;
      break;
  }

  NodeRegions& out = regions_[index];
  out.failure = fail_pre | (body & f);
  out.success = succ_pre | (body & s);
  out.running = body & r;
  out.influence = influence;
}

const ActionNode& ConvergenceAnalysis::ofAction(int action) const { return actions_.at(index_of_action_.at(action)); }

const ActionNode* ConvergenceAnalysis::activeAt(bt::Valuation x) const {
  const bt::TickResult t = tree_.tick(x);
  return t.active_action < 0 ? nullptr : &actions_[index_of_action_[t.active_action]];
}

int ConvergenceAnalysis::activeIndex(bt::Valuation x) const {
  const ActionNode* a = activeAt(x);
  return a ? a->index : 0;
}

int ConvergenceAnalysis::label(int index, bt::Valuation x) const {
  if (index < 1 || index > static_cast<int>(actions_.size())) {
    throw std::out_of_range("ConvergenceAnalysis::label: no action node with index " + std::to_string(index));
  }
  return actions_[index - 1].convergence(x) ? +1 : -1;
}

std::string ConvergenceAnalysis::format(const BooleanFunction& region) const { return region.toString(tree_.conditions()); }

}  // namespace cbtrl::analysis
