#include "cbtrl/summarize_command.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>
#include <vector>

namespace cbtrl::apps {

namespace {

using nlohmann::json;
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
  Stat success, timeout, failure, steps, viol_count, viol_pct, train_viol, reach, wall;
  std::vector<std::string> reach_list, train_viol_list;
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

int runSummarize(const std::string& dir, std::ostream& out, std::ostream& err) {
  try {
    std::map<std::string, Row> rows;
    std::vector<std::string> order;
    for (const std::string method : {"cbtrl", "btrl", "bt_penalty", "standard"}) {
      const fs::path m = fs::path(dir) / method;
      if (!fs::is_directory(m)) continue;
      std::vector<fs::path> seeds;
      for (const auto& e : fs::directory_iterator(m)) {
        if (e.is_directory() && fs::exists(e.path() / "train_summary.json")) seeds.push_back(e.path());
      }
      std::sort(seeds.begin(), seeds.end());
      for (const auto& s : seeds) {
        const json summary = readJson(s / "train_summary.json");
        Row& r = rows[method];
        if (r.seeds == 0) order.push_back(method);
        ++r.seeds;
        addEval(r, readJson(s / "eval.json"));
        const auto& controllers = summary.at("controllers");
        const std::string last = method == "standard" ? "Standard" : "Goal";
        if (controllers.contains(last)) {
          const auto& c = controllers.at(last);
          r.train_viol.add(c.at("violations").get<double>());
          r.train_viol_list.push_back(std::to_string(c.at("violations").get<long>()));
          const long reach = c.at("steps_to_target").get<long>();
          r.reach_list.push_back(reach < 0 ? "never" : std::to_string(reach));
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
           "episodes with a violation % | violations in pi_2 training (per seed) | pi_2 steps to 95% (per seed) | wall s |\n";
    out << "|---|---|---|---|---|---|---|---|---|---|---|\n";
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
          << r.failure.str(100) << " | " << r.steps.str() << " | " << r.viol_count.str(1, 2) << " | " << r.viol_pct.str()
          << " | " << train_viol << " | " << (reach.empty() ? "-" : reach) << " | " << r.wall.str() << " |\n";
    }
    return 0;
  } catch (const std::exception& e) {
    err << "cbtrl summarize: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace cbtrl::apps
