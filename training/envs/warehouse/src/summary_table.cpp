#include "cbtrl/training/warehouse/summary_table.h"

#include <algorithm>
#include <array>
#include <map>
#include <iterator>
#include <ostream>
#include <set>
#include <string>
#include <vector>

#include "cbtrl/envs/distance_field.h"
#include "cbtrl/envs/warehouse.h"
#include "cbtrl/envs/warehouse_layout.h"
#include "cbtrl/training/evaluation.h"
#include "cbtrl/training/run_files.h"
#include "cbtrl/training/run_tables.h"

namespace cbtrl::training::warehouse {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

// Where episodes began, by the start's distance from the forklift's route: the
// stop's reach (Safe's distance), the reach of Move's zone, 8 m, beyond.
constexpr double kStartEdges[] = {envs::WarehouseConstants::kSafeDistance, envs::DistanceField::kForkliftZoneReach, 8.0};
constexpr int kStartBins = std::size(kStartEdges) + 1;
std::string startBinName(int b) {
  if (b == 0) return "< " + formatNumber(kStartEdges[0]) + " m";
  if (b == kStartBins - 1) return "≥ " + formatNumber(kStartEdges[b - 1]) + " m";
  return formatNumber(kStartEdges[b - 1]) + " – " + formatNumber(kStartEdges[b]) + " m";
}

struct StartRow {
  SeedStat share, success, failure;  // of all episodes; of the bin's episodes
};

// One evaluation's episodes (its _episodes.csv) into the bins, one value a seed.
void addStarts(const CsvTable& t, std::array<StartRow, kStartBins>& rows) {
  const std::size_t x = t.column("start_base_x"), y = t.column("start_base_y"), outcome = t.column("outcome");
  const envs::WarehouseLayout layout = envs::WarehouseLayout::evaluation();
  std::array<double, kStartBins> n{}, successes{}, failures{};
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const auto& row = t.rows[i];
    const double d = envs::distanceToRoute(layout, {t.number(i, x), t.number(i, y)});
    const int b = static_cast<int>(std::upper_bound(std::begin(kStartEdges), std::end(kStartEdges), d) - std::begin(kStartEdges));
    n[b] += 1;
    successes[b] += row[outcome] == "success";
    failures[b] += row[outcome] == "failure";
  }
  const double total = std::max<double>(1, static_cast<double>(t.rows.size()));
  for (int b = 0; b < kStartBins; ++b) {
    rows[b].share.add(n[b] / total);
    if (n[b] > 0) rows[b].success.add(successes[b] / n[b]), rows[b].failure.add(failures[b] / n[b]);
  }
}

}  // namespace

// The paper's Table I over seeds: rows BTRL, BTRL w. pc, BT-Penalty, BT-Penalty w.
// pc, CBTRL (mean +- sd over seeds), then each controller alone in its set-up.
void writeSummaryTable(const fs::path& dir, std::ostream& out) {
  struct TableRow {
    int seeds = 0;
    SeedStat steps, success, timeout, failure;
    std::map<std::string, SeedStat> count, pct;
  };
  struct NodeRow {
    SeedStat steps_pct, success, timeout, failure;  // % of steps; % of episodes ending in the node
  };
  std::map<std::string, std::map<std::string, NodeRow>> by_node;  // method -> node -> stats
  std::map<std::string, int> node_seeds;                          // method -> evaluations with by_node
  std::vector<std::string> node_order;
  struct StageRow {
    SeedStat setup_success, setup_at_end, violations, steps_per_second;
  };
  std::map<std::string, TableRow> rows;
  std::map<std::string, std::map<std::string, StageRow>> stages;  // method -> stage -> stats
  std::vector<std::string> order, stage_order;
  std::set<std::string> conditions;
  std::map<std::string, std::array<StartRow, kStartBins>> starts;  // method -> bins
  auto addEpisodes = [&](const std::string& name, const fs::path& csv) {
    if (fs::exists(csv)) addStarts(readRunCsv(csv), starts[name]);
  };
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
      add(method, readRunJson(s / "eval.json"));
      addEpisodes(method, s / "eval_episodes.csv");
      if (fs::exists(s / "eval_with_pc.json")) {
        add(method + " w. pc", readRunJson(s / "eval_with_pc.json"));
        addEpisodes(method + " w. pc", s / "eval_with_pc_episodes.csv");
      }
      if (!fs::exists(s / "train_summary.json")) continue;
      const json summary = readRunJson(s / "train_summary.json");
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
  const std::vector<std::string> columns = violationColumns(conditions);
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
        for (SeedStat* stat : {&n.steps_pct, &n.success, &n.timeout, &n.failure}) {
          while (static_cast<int>(stat->values.size()) < node_seeds[name]) stat->add(0);
        }
        out << "| " << name << " | " << node << " | " << n.steps_pct.str(100) << " | " << n.success.str(100) << " | "
            << n.timeout.str(100) << " | " << n.failure.str(100) << " |\n";
      }
    }
    out << "\n";
  }
  if (!starts.empty()) {
    out << "Where the episodes began: success and failure by the start's distance from the forklift's route (the "
           "evaluation layout's; the robot is stopped within 3.7 m of the forklift's footprint, and Move's distance "
           "counts extra within 5.3 m of the route). From each run's eval_episodes.csv (mean ± sd over seeds).\n\n"
           "| method | start from the route | % of episodes | success % | failure % |\n|---|---|---|---|---|\n";
    for (const auto& name : order) {
      const auto it = starts.find(name);
      if (it == starts.end()) continue;
      for (int b = 0; b < kStartBins; ++b) {
        const StartRow& r = it->second[static_cast<std::size_t>(b)];
        out << "| " << name << " | " << startBinName(b) << " | " << r.share.str(100) << " | " << r.success.str(100) << " | "
            << r.failure.str(100) << " |\n";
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
          << (it->second.setup_at_end.values.empty() ? "" : " (at the end " + it->second.setup_at_end.str(100) + ")") << " | "
          << it->second.violations.str(1, 0) << " | " << it->second.steps_per_second.str(1, 0) << " |";
    }
    out << "\n";
  }
}

}  // namespace cbtrl::training::warehouse
