#include "cbtrl/analyze_command.h"

#include <nlohmann/json.hpp>

#include <ostream>

#include "cbtrl/analysis/convergence.h"
#include "cbtrl/btxml/xml_loader.h"
#include "cbtrl/valuation_parser.h"

namespace cbtrl::apps {

namespace {

using Json = nlohmann::ordered_json;

Json analysisJson(const analysis::ConvergenceAnalysis& a) {
  Json j;
  j["tree"] = a.tree().name();
  j["source"] = a.tree().source();
  j["conditions"] = a.tree().conditions();
  j["goal_region"] = a.format(a.goalRegion());
  Json list = Json::array();
  for (const auto& node : a.progression()) {
    list.push_back({{"index", node.index},
                    {"name", node.name},
                    {"controller", node.controller},
                    {"influence_region", a.format(node.influence)},
                    {"operating_region", a.format(node.operating)},
                    {"convergence_set", a.format(node.convergence)}});
  }
  j["progression"] = list;
  return j;
}

Json stateJson(const analysis::ConvergenceAnalysis& a, bt::Valuation x) {
  const analysis::ActionNode* active = a.activeAt(x);
  Json j;
  j["active"] = active ? Json(active->name) : Json(nullptr);
  j["active_index"] = active ? active->index : 0;
  j["root_status"] = std::string(bt::toString(a.tree().tick(x).status));
  Json order = Json::array();
  Json inside = Json::object();
  for (const auto& node : a.progression()) {
    order.push_back(node.name);
    inside[node.name] = node.convergence(x);
  }
  j["progression"] = order;
  j["in_convergence_set"] = inside;
  return j;
}

void printAnalysis(const analysis::ConvergenceAnalysis& a, std::ostream& out) {
  const bt::Tree& t = a.tree();
  out << "tree " << t.name() << " (" << t.source() << ")\n";
  out << "conditions:";
  for (const auto& c : t.conditions()) out << ' ' << c;
  out << "\ngoal region S_0: " << a.format(a.goalRegion()) << "\n";
  out << "progression (" << a.progression().size() << " action nodes):\n";
  for (const auto& node : a.progression()) {
    out << "  " << node.index << ". " << node.name << "  [controller " << node.controller << "]\n"
        << "     operating region Omega_" << node.index << ": " << a.format(node.operating) << "\n"
        << "     convergence set  C_" << node.index << ":     " << a.format(node.convergence) << "\n";
  }
}

void printState(const analysis::ConvergenceAnalysis& a, bt::Valuation x, std::ostream& out) {
  const analysis::ActionNode* active = a.activeAt(x);
  out << "root status: " << bt::toString(a.tree().tick(x).status) << "\n";
  out << "active: " << (active ? active->name + " (index " + std::to_string(active->index) + ")" : "none") << "\n";
  for (const auto& node : a.progression()) {
    out << "  " << node.index << ". " << node.name << (node.convergence(x) ? "  in C" : "  not in C") << node.index << "\n";
  }
}

}  // namespace

int runAnalyze(const AnalyzeOptions& options, std::ostream& out, std::ostream& err) {
  try {
    btxml::LoadOptions load;
    load.main_tree = options.main_tree;
    analysis::ConvergenceAnalysis a(btxml::loadTreeFile(options.tree_path, load), options.progression);
    if (options.state) {
      const bt::Valuation x = parseValuation(*options.state, a.tree());
      if (options.json) {
        out << stateJson(a, x).dump() << "\n";
      } else {
        printState(a, x, out);
      }
    } else if (options.json) {
      out << analysisJson(a).dump(2) << "\n";
    } else {
      printAnalysis(a, out);
    }
    return 0;
  } catch (const std::exception& e) {
    err << "cbtrl analyze: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace cbtrl::apps
