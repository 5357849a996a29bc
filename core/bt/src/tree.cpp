#include "cbtrl/bt/tree.h"

#include <algorithm>

namespace cbtrl::bt {

std::string_view toString(NodeKind kind) {
  switch (kind) {
    case NodeKind::Sequence:
      return "Sequence";
    case NodeKind::Fallback:
      return "Fallback";
    case NodeKind::ReactiveSequence:
      return "ReactiveSequence";
    case NodeKind::ReactiveFallback:
      return "ReactiveFallback";
    case NodeKind::Inverter:
      return "Inverter";
    case NodeKind::ForceSuccess:
      return "ForceSuccess";
    case NodeKind::ForceFailure:
      return "ForceFailure";
    case NodeKind::AlwaysSuccess:
      return "AlwaysSuccess";
    case NodeKind::AlwaysFailure:
      return "AlwaysFailure";
    case NodeKind::Condition:
      return "Condition";
    case NodeKind::Action:
      return "Action";
    case NodeKind::SubTree:
      return "SubTree";
  }
  return "Unknown";
}

bool isSequence(NodeKind kind) { return kind == NodeKind::Sequence || kind == NodeKind::ReactiveSequence; }
bool isFallback(NodeKind kind) { return kind == NodeKind::Fallback || kind == NodeKind::ReactiveFallback; }
bool isControl(NodeKind kind) { return isSequence(kind) || isFallback(kind); }
bool isDecorator(NodeKind kind) {
  return kind == NodeKind::Inverter || kind == NodeKind::ForceSuccess || kind == NodeKind::ForceFailure ||
         kind == NodeKind::SubTree;
}

Arity arityOf(NodeKind kind) {
  if (isControl(kind)) return {1, -1};
  if (isDecorator(kind)) return {1, 1};
  return {0, 0};
}

int Tree::conditionIndex(std::string_view id) const {
  const auto it = std::find(conditions_.begin(), conditions_.end(), id);
  return it == conditions_.end() ? -1 : static_cast<int>(it - conditions_.begin());
}

TickResult Tree::tick(Valuation valuation) const {
  TickResult result;
  result.status = tickNode(0, valuation, nullptr, result.active_action);
  return result;
}

TickResult Tree::tick(Valuation valuation, const ActionStatusFn& status_of) const {
  TickResult result;
  result.status = tickNode(0, valuation, status_of ? &status_of : nullptr, result.active_action);
  return result;
}

// Memory-less semantics: no node remembers anything between ticks. A Running child
// stops its parent at once, so at most one action runs and it is the active one.
Status Tree::tickNode(int index, Valuation valuation, const ActionStatusFn* status_of, int& active) const {
  const Node& node = nodes_[index];
  if (!node.failure_if.empty() && node.failure_if.evaluate(valuation)) return Status::Failure;
  if (!node.success_if.empty() && node.success_if.evaluate(valuation)) return Status::Success;

  switch (node.kind) {
    case NodeKind::Sequence:
    case NodeKind::ReactiveSequence:
      for (const int child : node.children) {
        const Status s = tickNode(child, valuation, status_of, active);
        if (s != Status::Success) return s;
      }
      return Status::Success;
    case NodeKind::Fallback:
    case NodeKind::ReactiveFallback:
      for (const int child : node.children) {
        const Status s = tickNode(child, valuation, status_of, active);
        if (s != Status::Failure) return s;
      }
      return Status::Failure;
    case NodeKind::Inverter: {
      const Status s = tickNode(node.children[0], valuation, status_of, active);
      if (s == Status::Running) return s;
      return s == Status::Success ? Status::Failure : Status::Success;
    }
    case NodeKind::ForceSuccess: {
      const Status s = tickNode(node.children[0], valuation, status_of, active);
      return s == Status::Running ? s : Status::Success;
    }
    case NodeKind::ForceFailure: {
      const Status s = tickNode(node.children[0], valuation, status_of, active);
      return s == Status::Running ? s : Status::Failure;
    }
    case NodeKind::SubTree:
      return tickNode(node.children[0], valuation, status_of, active);
    case NodeKind::AlwaysSuccess:
      return Status::Success;
    case NodeKind::AlwaysFailure:
      return Status::Failure;
    case NodeKind::Condition:
      return ((valuation >> node.condition) & 1U) ? Status::Success : Status::Failure;
    case NodeKind::Action: {
      const Status s = status_of ? (*status_of)(node.action) : Status::Running;
      if (s == Status::Running) active = node.action;
      return s;
    }
  }
  return Status::Failure;
}

}  // namespace cbtrl::bt
