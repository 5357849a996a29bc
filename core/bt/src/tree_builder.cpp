#include <algorithm>
#include <string>

#include "cbtrl/bt/tree.h"

namespace cbtrl::bt {

TreeError::TreeError(SourceLocation where, std::string node, std::string message)
    : std::runtime_error(where.file + ":" + std::to_string(where.line) + ": node '" + node + "': " + message),
      where_(std::move(where)),
      node_(std::move(node)),
      message_(std::move(message)) {}

TreeBuilder::TreeBuilder(std::string tree_name, std::string source) : name_(std::move(tree_name)), source_(std::move(source)) {}

int TreeBuilder::add(NodeKind kind, std::string id, std::string name, SourceLocation where) {
  Node node;
  node.kind = kind;
  if (where.file.empty()) where.file = source_;
  node.where = std::move(where);
  node.id = std::move(id);
  node.name = !name.empty() ? std::move(name) : (!node.id.empty() ? node.id : std::string(toString(kind)));
  const bool needs_id = kind == NodeKind::Condition || kind == NodeKind::Action || kind == NodeKind::SubTree;
  if (needs_id && node.id.empty()) {
    throw TreeError(node.where, node.name, std::string(toString(kind)) + " needs an ID");
  }
  if (kind == NodeKind::Condition) node.condition = intern(node.id, node);
  nodes_.push_back(std::move(node));
  const int handle = static_cast<int>(nodes_.size()) - 1;
  if (root_ < 0) root_ = handle;
  return handle;
}

void TreeBuilder::addChild(int parent, int child) {
  if (parent < 0 || parent >= nodeCount() || child < 0 || child >= nodeCount() || parent == child) {
    throw std::logic_error("TreeBuilder::addChild: bad node handle");
  }
  nodes_[parent].children.push_back(child);
}

void TreeBuilder::setRoot(int node) {
  if (node < 0 || node >= nodeCount()) throw std::logic_error("TreeBuilder::setRoot: bad node handle");
  root_ = node;
}

int TreeBuilder::intern(std::string_view condition_id, const Node& user) {
  const auto it = std::find(conditions_.begin(), conditions_.end(), condition_id);
  if (it != conditions_.end()) return static_cast<int>(it - conditions_.begin());
  if (static_cast<int>(conditions_.size()) == kMaxConditions) {
    throw TreeError(user.where, user.name, "a tree may use at most " + std::to_string(kMaxConditions) + " distinct conditions");
  }
  conditions_.emplace_back(condition_id);
  return static_cast<int>(conditions_.size()) - 1;
}

Expression TreeBuilder::parseExpression(int node, std::string_view text, std::string_view attribute) {
  const Node& user = nodes_.at(node);
  try {
    return Expression::parse(text, [&](std::string_view id) { return intern(id, user); });
  } catch (const ExpressionError& e) {
    throw TreeError(user.where, user.name, std::string(attribute) + "=\"" + std::string(text) + "\": " + e.what());
  }
}

void TreeBuilder::setSuccessIf(int node, std::string_view text) {
  Expression e = parseExpression(node, text, "_successIf");
  nodes_.at(node).success_if = std::move(e);
}

void TreeBuilder::setFailureIf(int node, std::string_view text) {
  Expression e = parseExpression(node, text, "_failureIf");
  nodes_.at(node).failure_if = std::move(e);
}

void TreeBuilder::setPort(int node, std::string key, std::string value) {
  nodes_.at(node).ports.insert_or_assign(std::move(key), std::move(value));
}

void TreeBuilder::setDeclaredProgression(std::vector<std::string> action_names) {
  declared_progression_ = std::move(action_names);
}

Tree TreeBuilder::build() && {
  if (root_ < 0) throw TreeError({source_, 0}, name_, "the tree has no nodes");

  for (const Node& node : nodes_) {
    const Arity arity = arityOf(node.kind);
    const int n = static_cast<int>(node.children.size());
    if (n < arity.min || (arity.max >= 0 && n > arity.max)) {
      std::string expected = arity.max < 0            ? "at least " + std::to_string(arity.min)
                             : arity.min == arity.max ? "exactly " + std::to_string(arity.min)
                                                      : std::to_string(arity.min) + " to " + std::to_string(arity.max);
      throw TreeError(node.where, node.name,
                      std::string(toString(node.kind)) + " takes " + expected + " child" + (arity.max == 1 ? "" : "ren") +
                          ", got " + std::to_string(n));
    }
  }

  // Renumber in depth-first pre-order from the root; a node reached twice would
  // make the "tree" a DAG, which the tick semantics and the analysis do not allow.
  Tree tree;
  tree.name_ = std::move(name_);
  tree.source_ = std::move(source_);
  tree.conditions_ = std::move(conditions_);
  tree.declared_progression_ = std::move(declared_progression_);
  std::vector<int> new_index(nodes_.size(), -1);
  std::vector<int> stack{root_};
  std::vector<int> order;
  while (!stack.empty()) {
    const int handle = stack.back();
    stack.pop_back();
    if (new_index[handle] >= 0) {
      throw TreeError(nodes_[handle].where, nodes_[handle].name, "node has more than one parent");
    }
    new_index[handle] = static_cast<int>(order.size());
    order.push_back(handle);
    const auto& children = nodes_[handle].children;
    for (auto it = children.rbegin(); it != children.rend(); ++it) stack.push_back(*it);
  }
  tree.nodes_.reserve(order.size());
  for (const int handle : order) {
    Node node = std::move(nodes_[handle]);
    for (int& child : node.children) child = new_index[child];
    if (node.kind == NodeKind::Action) {
      node.action = static_cast<int>(tree.actions_.size());
      tree.actions_.push_back(static_cast<int>(tree.nodes_.size()));
    }
    tree.nodes_.push_back(std::move(node));
  }
  return tree;
}

}  // namespace cbtrl::bt
