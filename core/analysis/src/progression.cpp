#include "cbtrl/analysis/progression.h"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "cbtrl/bt/name_list.h"

namespace cbtrl::analysis {

std::vector<std::string> actionDisplayNames(const bt::Tree& tree) {
  std::map<std::string, int> uses;
  for (const int node : tree.actions()) ++uses[tree.node(node).name];
  std::map<std::string, int> seen;
  std::vector<std::string> names;
  for (const int node : tree.actions()) {
    const std::string& name = tree.node(node).name;
    names.push_back(uses[name] > 1 ? name + "#" + std::to_string(++seen[name]) : name);
  }
  return names;
}

namespace {
void collect(const bt::Tree& tree, int index, std::vector<int>& out) {
  const bt::Node& node = tree.node(index);
  if (node.kind == bt::NodeKind::Action) {
    out.push_back(node.action);
    return;
  }
  if (bt::isFallback(node.kind)) {
    for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) collect(tree, *it, out);
  } else {
    for (const int child : node.children) collect(tree, child, out);
  }
}
}  // namespace

std::vector<int> defaultProgression(const bt::Tree& tree) {
  std::vector<int> order;
  if (!tree.nodes().empty()) collect(tree, 0, order);
  return order;
}

std::vector<int> progressionFromNames(const bt::Tree& tree, std::span<const std::string> names) {
  const std::vector<std::string> display = actionDisplayNames(tree);
  std::vector<int> order;
  std::vector<bool> used(display.size(), false);
  for (const std::string& name : names) {
    const auto it = std::find(display.begin(), display.end(), name);
    if (it == display.end()) {
      throw std::runtime_error("progression order: '" + name + "' is not an action of tree '" + tree.name() +
                               "' (its actions: " + bt::nameList(display) + ")");
    }
    const auto a = static_cast<std::size_t>(it - display.begin());
    if (used[a]) throw std::runtime_error("progression order: action '" + name + "' is listed twice");
    used[a] = true;
    order.push_back(static_cast<int>(a));
  }
  for (std::size_t a = 0; a < display.size(); ++a) {
    if (!used[a]) throw std::runtime_error("progression order: action '" + display[a] + "' is missing");
  }
  return order;
}

}  // namespace cbtrl::analysis
