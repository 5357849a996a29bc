#include "cbtrl/summarize_command.h"

#include "cbtrl/training/evaluation.h"
#include "cbtrl/training/figures.h"

#include <nlohmann/json.hpp>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <algorithm>
#include <map>
#include <set>
#include <ostream>
#include <sstream>
#include <tuple>
#include <vector>

namespace cbtrl::apps {

namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

struct Stat {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  std::string str(double scale = 1, int precision = 3) const {
    if (v.empty()) return "-";
    double m = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    s = v.size() > 1 ? std::sqrt(s / static_cast<double>(v.size() - 1)) : 0.0;
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(precision > 0 ? 1 : 0);
    o << m * scale << " ± " << s * scale;
    return o.str();
  }
};

// Ordered: train_summary.json lists its stages in training order.
json readJson(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error(p.string() + ": missing");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw std::runtime_error(p.string() + ": " + e.what());
  }
}

struct Row {
  int seeds = 0;
  Stat success, timeout, failure, steps, viol_count, viol_pct, train_viol, reach, reach_seconds, wall;
  std::vector<std::string> reach_list, train_viol_list;
  int robust = 0;  ///< seeds whose final evaluation met the target with no violation in pi_2's training
};

void addEval(Row& r, const json& e) {
  r.success.add(e.at("success_rate").get<double>());
  r.timeout.add(e.at("timeout_rate").get<double>());
  r.failure.add(e.at("failure_rate").get<double>());
  if (e.at("success_rate").get<double>() > 0) r.steps.add(e.at("steps_to_complete").at("mean").get<double>());
  double count = 0, pct = 0;
  for (const auto& [name, v] : e.at("violations").items()) {
    count += v.at("count").get<double>();
    pct = std::max(pct, v.at("episodes_pct").get<double>());
  }
  r.viol_count.add(count / e.at("episodes").get<double>());
  r.viol_pct.add(pct);
}

// DIR/<method>/*/ that hold `file`, in name order (seed1, seed2, ...).
std::vector<fs::path> runsOf(const fs::path& method_dir, const char* file) {
  std::vector<fs::path> runs;
  if (!fs::is_directory(method_dir)) return runs;
  for (const auto& e : fs::directory_iterator(method_dir)) {
    if (e.is_directory() && fs::exists(e.path() / file)) runs.push_back(e.path());
  }
  // seed2 before seed10: by the name's text before its trailing number, then the number.
  auto key = [](const fs::path& p) {
    const std::string name = p.filename().string();
    std::size_t digits = name.size();
    while (digits > 0 && std::isdigit(static_cast<unsigned char>(name[digits - 1]))) --digits;
    const std::string number = name.substr(digits);
    return std::make_tuple(name.substr(0, digits), number.size(), number);
  };
  std::sort(runs.begin(), runs.end(), [&](const fs::path& a, const fs::path& b) { return key(a) < key(b); });
  return runs;
}

// The method directories of DIR: the known ones in `known` order, then any other
// directory holding runs (a variant such as cbtrl_ppo), by name.
std::vector<std::string> methodsIn(const fs::path& dir, std::initializer_list<const char*> known) {
  std::vector<std::string> methods(known.begin(), known.end());
  std::vector<std::string> others;
  if (fs::is_directory(dir)) {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (e.is_directory() && std::find(methods.begin(), methods.end(), name) == methods.end()) others.push_back(name);
    }
  }
  std::sort(others.begin(), others.end());
  methods.insert(methods.end(), others.begin(), others.end());
  return methods;
}

// The paper's Table I over seeds: rows BTRL, BTRL w. pc, BT-Penalty, BT-Penalty w.
// pc, CBTRL (mean +- sd over seeds), then each controller alone in its set-up.
void warehouseTable(const fs::path& dir, std::ostream& out) {
  struct TableRow {
    int seeds = 0;
    Stat steps, success, timeout, failure;
    std::map<std::string, Stat> count, pct;
  };
  struct NodeRow {
    Stat steps_pct, success, timeout, failure;  // % of steps; % of episodes ending in the node
  };
  std::map<std::string, std::map<std::string, NodeRow>> by_node;  // method -> node -> stats
  std::map<std::string, int> node_seeds;                          // method -> evaluations with by_node
  std::vector<std::string> node_order;
  struct StageRow {
    Stat setup_success, setup_at_end, violations, steps_per_second;
  };
  std::map<std::string, TableRow> rows;
  std::map<std::string, std::map<std::string, StageRow>> stages;  // method -> stage -> stats
  std::vector<std::string> order, stage_order;
  std::set<std::string> conditions;
  auto add = [&](const std::string& name, const json& e) {
    TableRow& r = rows[name];
    if (r.seeds++ == 0) order.push_back(name);
    if (e.at("success_rate").get<double>() > 0) r.steps.add(e.at("steps_to_complete").at("mean").get<double>());
    r.success.add(e.at("success_rate").get<double>());
    r.timeout.add(e.at("timeout_rate").get<double>());
    r.failure.add(e.at("failure_rate").get<double>());
    for (const auto& [c, v] : e.at("violations").items()) {
      conditions.insert(c);
      r.count[c].add(v.at("count").get<double>());
      r.pct[c].add(v.at("episodes_pct").get<double>() / 100);
    }
    if (!e.contains("by_node")) return;  // written before eval.json had it
    const double episodes = std::max(1.0, e.at("episodes").get<double>());
    ++node_seeds[name];
    for (const auto& [node, v] : e.at("by_node").items()) {
      if (std::find(node_order.begin(), node_order.end(), node) == node_order.end()) node_order.push_back(node);
      NodeRow& n = by_node[name][node];
      n.steps_pct.add(v.at("steps_pct").get<double>() / 100);
      n.success.add(v.at("ended_success").get<double>() / episodes);
      n.timeout.add(v.at("ended_timeout").get<double>() / episodes);
      n.failure.add(v.at("ended_failure").get<double>() / episodes);
    }
  };
  for (const std::string& method : methodsIn(dir, {"btrl", "bt_penalty", "cbtrl"})) {
    for (const auto& s : runsOf(dir / method, "eval.json")) {
      add(method, readJson(s / "eval.json"));
      if (fs::exists(s / "eval_with_pc.json")) add(method + " w. pc", readJson(s / "eval_with_pc.json"));
      if (!fs::exists(s / "train_summary.json")) continue;
      const json summary = readJson(s / "train_summary.json");
      for (const auto& [stage, c] : summary.at("controllers").items()) {
        if (std::find(stage_order.begin(), stage_order.end(), stage) == stage_order.end()) stage_order.push_back(stage);
        StageRow& st = stages[method][stage];
        if (c.contains("setup_eval")) {
          st.setup_success.add(c.at("setup_eval").at("success").get<double>());
          if (c.at("setup_eval").contains("at_end")) st.setup_at_end.add(c.at("setup_eval").at("at_end").get<double>());
        }
        st.violations.add(c.at("violations").get<double>());
        const double wall = c.at("wall_seconds").get<double>();
        if (wall > 0) st.steps_per_second.add(c.at("controller_steps").get<double>() / wall);
      }
    }
  }
  // Table I's order of rows.
  std::vector<std::string> rank = {"btrl", "btrl w. pc", "bt_penalty", "bt_penalty w. pc", "cbtrl"};
  std::stable_sort(order.begin(), order.end(), [&](const std::string& a, const std::string& b) {
    return std::find(rank.begin(), rank.end(), a) < std::find(rank.begin(), rank.end(), b);
  });
  const std::vector<std::string> columns = training::violationColumns(conditions);
  out << "| method | seeds | steps to complete | success % | timeout % | failure % |";
  for (const auto& c : columns) out << ' ' << c << " viol. |";
  out << "\n|---|---|---|---|---|---|";
  for (std::size_t i = 0; i < columns.size(); ++i) out << "---|";
  out << "\n";
  for (const auto& name : order) {
    const TableRow& r = rows.at(name);
    out << "| " << name << " | " << r.seeds << " | " << r.steps.str(1, 0) << " | " << r.success.str(100) << " | "
        << r.timeout.str(100) << " | " << r.failure.str(100) << " |";
    for (const auto& c : columns) {
      const auto it = r.count.find(c);
      out << ' ' << (it == r.count.end() ? "-" : it->second.str(1, 0) + " (" + r.pct.at(c).str(100) + "%)") << " |";
    }
    out << "\n";
  }
  out << "\nViolations: count of transitions and % of episodes with one, over each seed's evaluation episodes "
         "(mean ± sd over seeds).\n\n";
  if (!by_node.empty()) {
    out << "Where the evaluation's time went and its episodes ended, by the node acting (mean ± sd over seeds; a seed "
           "whose episodes never reached a node counts 0 there).\n\n"
           "| method | node | % of steps | ended there: success % | timeout % | failure % |\n|---|---|---|---|---|---|\n";
    for (const auto& name : order) {
      const auto m = by_node.find(name);
      if (m == by_node.end()) continue;
      for (const auto& node : node_order) {
        const auto it = m->second.find(node);
        if (it == m->second.end()) continue;
        NodeRow n = it->second;
        for (Stat* stat : {&n.steps_pct, &n.success, &n.timeout, &n.failure}) {
          while (static_cast<int>(stat->v.size()) < node_seeds[name]) stat->add(0);
        }
        out << "| " << name << " | " << node << " | " << n.steps_pct.str(100) << " | " << n.success.str(100) << " | "
            << n.timeout.str(100) << " | " << n.failure.str(100) << " |\n";
      }
    }
    out << "\n";
  }
  out << "Each controller alone in its set-up after its stage (and, for one trained again later, at the end of the run).\n\n";
  out << "| controller (stage) |";
  std::vector<std::string> methods;
  for (const std::string& m : methodsIn(dir, {"btrl", "bt_penalty", "cbtrl"})) {
    if (stages.count(m)) methods.push_back(m);
  }
  for (const auto& m : methods)
    out << ' ' << m << ": alone in its set-up % | " << m << ": violations in training | " << m << ": controller steps/s |";
  out << "\n|---|";
  for (std::size_t i = 0; i < 3 * methods.size(); ++i) out << "---|";
  out << "\n";
  for (const auto& st : stage_order) {
    out << "| " << st << " |";
    for (const auto& m : methods) {
      const auto it = stages[m].find(st);
      if (it == stages[m].end()) {
        out << " - | - | - |";
        continue;
      }
      out << ' ' << it->second.setup_success.str(100)
          << (it->second.setup_at_end.v.empty() ? "" : " (at the end " + it->second.setup_at_end.str(100) + ")") << " | "
          << it->second.violations.str(1, 0) << " | " << it->second.steps_per_second.str(1, 0) << " |";
    }
    out << "\n";
  }
}

bool isWarehouse(const fs::path& dir) {
  for (const std::string& method : methodsIn(dir, {"btrl", "bt_penalty", "cbtrl"})) {
    const fs::path m = dir / method;
    if (!fs::is_directory(m)) continue;
    for (const auto& e : fs::directory_iterator(m)) {
      const fs::path config = e.path() / "config.yaml";
      if (!fs::exists(config)) continue;
      std::ifstream in(config);
      std::string line;
      while (std::getline(in, line)) {
        if (line.rfind("env:", 0) == 0) return line.find("warehouse") != std::string::npos;
      }
    }
  }
  return false;
}

}  // namespace

int runSummarize(const std::string& dir, std::ostream& out, std::ostream& err, const std::string& figures) {
  try {
    if (!figures.empty()) {
      std::vector<std::pair<std::string, std::vector<fs::path>>> runs;
      for (const std::string& method : methodsIn(dir, {"btrl", "bt_penalty", "cbtrl", "standard"})) {
        auto seeds = runsOf(fs::path(dir) / method, "metrics.csv");
        if (!seeds.empty()) runs.push_back({method, std::move(seeds)});
      }
      std::vector<std::string> names;  // the stages of the first run, in training order
      if (!runs.empty() && fs::exists(runs.front().second.front() / "train_summary.json")) {
        const json summary = readJson(runs.front().second.front() / "train_summary.json");
        for (const auto& [stage, c] : summary.at("controllers").items()) names.push_back(stage);
      }
      training::writeMethodComparison(figures, runs, names);
    }
    if (isWarehouse(dir)) {
      warehouseTable(dir, out);
      return 0;
    }
    std::map<std::string, Row> rows;
    std::vector<std::string> order;
    for (const std::string& method : methodsIn(dir, {"cbtrl", "btrl", "bt_penalty", "standard"})) {
      for (const auto& s : runsOf(fs::path(dir) / method, "train_summary.json")) {
        const json summary = readJson(s / "train_summary.json");
        Row& r = rows[method];
        if (r.seeds == 0) order.push_back(method);
        ++r.seeds;
        const json eval = readJson(s / "eval.json");
        addEval(r, eval);
        const auto& controllers = summary.at("controllers");
        const std::string last = summary.value("method", method) == "standard" ? "Standard" : "Goal";
        if (controllers.contains(last)) {
          const auto& c = controllers.at(last);
          r.train_viol.add(c.at("violations").get<double>());
          r.train_viol_list.push_back(std::to_string(c.at("violations").get<long>()));
          const long reach = c.at("steps_to_target").get<long>();
          r.reach_list.push_back(reach < 0 ? "never" : std::to_string(reach));
          // Summaries written before the field have no figure: left out, not counted as never.
          if (reach >= 0 && c.value("run_seconds_to_target", -1.0) >= 0)
            r.reach_seconds.add(c.at("run_seconds_to_target").get<double>());
          r.robust += eval.at("success_rate").get<double>() >= summary.at("success_target").get<double>() &&
                      c.at("violations").get<long>() == 0;
        }
        r.wall.add(summary.at("wall_seconds").get<double>());
        if (fs::exists(s / "eval_with_pc.json")) {
          Row& pc = rows[method + " w. pc"];
          if (pc.seeds == 0) order.push_back(method + " w. pc");
          ++pc.seeds;
          addEval(pc, readJson(s / "eval_with_pc.json"));
        }
      }
    }
    out << "| method | seeds | success % | timeout % | failure % | steps to complete | eval violations / episode | "
           "episodes with a violation % | violations in pi_2 training (per seed) | pi_2 steps to 95% (per seed) | "
           "run s to 95% (seeds that reached it) | seeds at the target, 0 pi_2 violations | wall s |\n";
    out << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& name : order) {
      const Row& r = rows.at(name);
      std::string reach;
      for (const auto& s : r.reach_list) reach += (reach.empty() ? "" : ", ") + s;
      // Per seed too: at small counts the mean's rounding hides whether any seed had one.
      std::string train_viol = r.train_viol.str(1, 0);
      if (!r.train_viol_list.empty()) {
        train_viol += " (";
        for (std::size_t i = 0; i < r.train_viol_list.size(); ++i) train_viol += (i ? ", " : "") + r.train_viol_list[i];
        train_viol += ")";
      }
      out << "| " << name << " | " << r.seeds << " | " << r.success.str(100) << " | " << r.timeout.str(100) << " | "
          << r.failure.str(100) << " | " << r.steps.str() << " | " << r.viol_count.str(1, 2) << " | " << r.viol_pct.str() << " | "
          << train_viol << " | " << (reach.empty() ? "-" : reach) << " | " << r.reach_seconds.str() << " | "
          << (r.train_viol_list.empty() ? "-" : std::to_string(r.robust) + "/" + std::to_string(r.seeds)) << " | " << r.wall.str()
          << " |\n";
    }
    return 0;
  } catch (const std::exception& e) {
    err << "cbtrl summarize: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace cbtrl::apps
