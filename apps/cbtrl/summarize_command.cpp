#include "cbtrl/summarize_command.h"

#include "cbtrl/training/evaluation.h"
#include "cbtrl/training/environments.h"
#include "cbtrl/training/figures.h"
#include "cbtrl/training/run_tables.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <algorithm>
#include <map>
#include <ostream>
#include <vector>

namespace cbtrl::apps {

namespace {

using training::methodsIn;
using training::readRunJson;
using training::runsEnvironment;
using training::runsOf;
using training::SeedStat;

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

struct Row {
  int seeds = 0;
  SeedStat success, timeout, failure, steps, viol_count, viol_pct, train_viol, reach, reach_seconds, wall;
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
        const json summary = readRunJson(runs.front().second.front() / "train_summary.json");
        for (const auto& [stage, c] : summary.at("controllers").items()) names.push_back(stage);
      }
      training::writeMethodComparison(figures, runs, names);
    }
    // The environment's own table if it has one (the warehouse: the paper's Table I).
    const std::string env = runsEnvironment(dir);
    const std::vector<std::string> known = training::environmentNames();
    if (std::find(known.begin(), known.end(), env) != known.end()) {
      if (const auto& table = training::environment(env).summary_table) {
        table(dir, out);
        return 0;
      }
    }
    std::map<std::string, Row> rows;
    std::vector<std::string> order;
    for (const std::string& method : methodsIn(dir, {"cbtrl", "btrl", "bt_penalty", "standard"})) {
      for (const auto& s : runsOf(fs::path(dir) / method, "train_summary.json")) {
        const json summary = readRunJson(s / "train_summary.json");
        Row& r = rows[method];
        if (r.seeds == 0) order.push_back(method);
        ++r.seeds;
        const json eval = readRunJson(s / "eval.json");
        addEval(r, eval);
        const auto& controllers = summary.at("controllers");
        // The last stage's figures (goal-reach-2d's pi_2, or the Standard controller of flat RL).
        const std::string last = controllers.empty() ? std::string() : std::prev(controllers.end()).key();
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
          addEval(pc, readRunJson(s / "eval_with_pc.json"));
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
