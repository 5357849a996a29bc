#include "cbtrl/view/run_view.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "cbtrl/analysis/convergence.h"
#include "cbtrl/io/bounded_file.h"
#include "cbtrl/training/environments.h"
#include "cbtrl/training/run_files.h"
#include "cbtrl/training/run_setup.h"
#include "cbtrl/training/train_config.h"

namespace cbtrl::view {

namespace {

using Json = nlohmann::ordered_json;
namespace fs = std::filesystem;

constexpr std::uintmax_t kMaxJsonBytes = 64u << 20;      // a run's summaries and live status
constexpr std::uintmax_t kMaxMetricsBytes = 512u << 20;  // metrics.csv of a long run
constexpr std::uintmax_t kMaxViolationsBytes = 512u << 20;

std::optional<Json> readJsonIfThere(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  const std::string text = io::readRegularFile(path, kMaxJsonBytes, "a run file");
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path.string() + ": not JSON (" + e.what() + ")");
  }
}

// A number, null for an empty field, the text otherwise (the controller column).
Json csvValue(const std::string& field) {
  if (field.empty()) return nullptr;
  long long whole = 0;
  if (const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), whole);
      ec == std::errc() && end == field.data() + field.size()) {
    return whole;
  }
  double v = 0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
  if (ec == std::errc() && end == field.data() + field.size()) return std::isfinite(v) ? Json(v) : Json(nullptr);
  return field;
}

fs::file_time_type modified(const fs::path& p) {
  std::error_code ec;
  const auto t = fs::last_write_time(p, ec);
  return ec ? fs::file_time_type::min() : t;
}

}  // namespace

struct RunView::Loaded {
  training::TrainConfig config;
  std::unique_ptr<training::RunContext> run;
  struct EstimatorFile {
    fs::path path;
    fs::file_time_type time{};
    std::uintmax_t size = 0;
    std::uint64_t version = 0;
  };
  std::map<int, EstimatorFile> estimators;  // which checkpoint each node's estimator holds
};

RunView::RunView(fs::path run_dir) : dir_(std::move(run_dir)) {
  if (!fs::is_directory(dir_)) throw std::runtime_error(dir_.string() + ": not a run directory");
}

RunView::~RunView() = default;

RunView::Loaded& RunView::loaded() {
  if (loaded_) return *loaded_;
  const fs::path config_path = dir_ / "config.yaml";
  if (!fs::exists(config_path)) throw RequestError(config_path.string() + " is not written yet: the run has not started");
  auto l = std::make_unique<Loaded>();
  l->config = training::loadTrainConfig(config_path);
  l->run = training::makeRunContext(l->config);
  loaded_ = std::move(l);
  return *loaded_;
}

Json RunView::run() {
  std::lock_guard lock(mutex_);
  Json j;
  j["directory"] = fs::absolute(dir_).lexically_normal().string();
  if (!fs::exists(dir_ / "config.yaml")) {
    j["config"] = false;
    return j;
  }
  Loaded& l = loaded();
  const training::TrainConfig& c = l.config;
  j["config"] = true;
  j["env"] = c.env;
  j["method"] = training::toString(c.method);
  j["algorithm"] = c.algorithm;
  j["seed"] = c.seed;
  j["tree"] = l.run->config.tree;
  j["mask_threshold"] = c.feasibility.threshold;
  if (!c.feasibility.node_thresholds.empty()) j["node_mask_thresholds"] = c.feasibility.node_thresholds;
  Json stages = Json::array();
  for (std::size_t s = 0; s < c.stages.size(); ++s) {
    stages.push_back({{"stage", s},
                      {"name", training::stageName(c, s)},
                      {"controller", c.stages[s].controller},
                      {"setup", c.stages[s].setup},
                      {"steps", c.stages[s].steps},
                      {"constrained_nodes", training::constrainedNodes(*l.run, s)}});
  }
  j["stages"] = std::move(stages);
  if (auto s = readJsonIfThere(dir_ / "train_summary.json")) j["train_summary"] = std::move(*s);
  if (auto e = readJsonIfThere(dir_ / "eval.json")) {
    e->erase("trajectories");  // the page draws the table, not the recorded paths
    j["eval"] = std::move(*e);
  }
  j["finished"] = fs::exists(dir_ / "train_summary.json");
  return j;
}

Json RunView::tree() {
  std::lock_guard lock(mutex_);
  const analysis::ConvergenceAnalysis& a = *loaded().run->analysis;
  const bt::Tree& t = a.tree();
  std::map<int, const analysis::ActionNode*> action_at;  // tree node index -> progression entry
  for (const auto& n : a.progression()) action_at[n.node] = &n;
  Json nodes = Json::array();
  for (std::size_t i = 0; i < t.nodes().size(); ++i) {
    const bt::Node& n = t.nodes()[i];
    Json j;
    j["index"] = i;
    j["kind"] = std::string(bt::toString(n.kind));
    j["name"] = n.name;
    if (!n.id.empty()) j["id"] = n.id;
    j["children"] = n.children;
    if (const auto found = action_at.find(static_cast<int>(i)); found != action_at.end()) {
      const analysis::ActionNode& an = *found->second;
      j["progression_index"] = an.index;
      j["controller"] = an.controller;
      j["influence_region"] = a.format(an.influence);
      j["operating_region"] = a.format(an.operating);
      j["convergence_set"] = a.format(an.convergence);
    }
    nodes.push_back(std::move(j));
  }
  Json j;
  j["name"] = t.name();
  j["conditions"] = t.conditions();
  j["goal_region"] = a.format(a.goalRegion());
  j["progression"] = a.progressionNames();
  j["nodes"] = std::move(nodes);
  return j;
}

Json RunView::metrics() {
  std::lock_guard lock(mutex_);
  const fs::path path = dir_ / "metrics.csv";
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) return Json{{"columns", Json::array()}, {"rows", Json::array()}, {"note", path.string() + " is not written yet"}};
  const auto time = modified(path);
  if (size == metrics_cache_.size && time == metrics_cache_.time) return metrics_cache_.json;
  const std::string text = io::readRegularFile(path, kMaxMetricsBytes, "metrics");
  std::istringstream in(text);
  std::string line;
  Json j;
  j["columns"] = Json::array();
  j["rows"] = Json::array();
  if (std::getline(in, line)) j["columns"] = training::splitCsvLine(line);
  const std::size_t width = j["columns"].size();
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    auto fields = training::splitCsvLine(line);
    if (fields.size() != width) continue;  // a row being written (the writer flushes whole rows)
    Json row = Json::array();
    for (const auto& f : fields) row.push_back(csvValue(f));
    j["rows"].push_back(std::move(row));
  }
  // Each constraint's violations, from violations.csv (one row per violation, by node name).
  const fs::path violations = dir_ / "violations.csv";
  if (fs::exists(violations)) {
    std::istringstream v(io::readRegularFile(violations, kMaxViolationsBytes, "violations"));
    std::map<std::string, long> by_node;
    if (std::getline(v, line)) {
      const auto header = training::splitCsvLine(line);
      const auto column = std::find(header.begin(), header.end(), "node");
      if (column != header.end()) {
        const std::size_t k = static_cast<std::size_t>(column - header.begin());
        while (std::getline(v, line)) {
          const auto fields = training::splitCsvLine(line);
          if (fields.size() == header.size()) ++by_node[fields[k]];
        }
      }
    }
    j["violations_by_node"] = by_node;
  }
  metrics_cache_ = {time, size, j};
  return j;
}

Json RunView::processes() {
  std::lock_guard lock(mutex_);
  if (auto j = readJsonIfThere(dir_ / "live" / "processes.json")) return *j;
  return Json{{"processes", Json::array()},
              {"note", "no live/processes.json: the run was not started by cbtrl launch, or has not reported yet"}};
}

void RunView::loadNewestEstimator(Loaded& l, int node) {
  const training::EnvironmentEntry& env = training::environment(l.config.env);
  if (!env.feasibility_map || !env.feasibility_mask) {
    throw RequestError("the view draws no feasibility map or mask for " + l.config.env + " (its environment has none)");
  }
  if (!l.run->feasibility || !l.run->feasibility->hasEstimator(node)) {
    throw RequestError("node " + std::to_string(node) + " has no feasibility estimator in this run");
  }
  // The trainer's live checkpoint (cbtrl launch) or the run's (the end of each stage), whichever is newer.
  const std::string file = "estimator_node" + std::to_string(node) + ".ckpt";
  fs::path newest;
  fs::file_time_type newest_time{};
  for (const fs::path& p : {dir_ / "feasibility" / file, dir_ / "checkpoints" / file}) {
    const auto time = modified(p);  // min() when it is not there
    if (fs::exists(p) && (newest.empty() || time > newest_time)) newest = p, newest_time = time;
  }
  if (newest.empty()) throw RequestError("no checkpoint of node " + std::to_string(node) + "'s estimator yet (" + file + ")");
  Loaded::EstimatorFile& held = l.estimators[node];
  std::error_code ec;
  const auto size = fs::file_size(newest, ec);
  if (held.path == newest && held.time == newest_time && held.size == size) return;
  const auto networks = training::loadNetworks(newest);  // checked: magic, CRC, shape when loaded
  if (networks.empty()) throw std::runtime_error(newest.string() + ": holds no network");
  l.run->feasibility->load(node, networks.front());
  // The time seen before the load: a file rewritten meanwhile is loaded again next time.
  held = {newest, newest_time, size, networks.front().version};
}

Json RunView::feasibility(int node, int columns, int rows) {
  if (columns < 1 || columns > 400 || rows < 1 || rows > 400) {
    throw RequestError("columns and rows must be 1..400, not " + std::to_string(columns) + " x " + std::to_string(rows));
  }
  std::lock_guard lock(mutex_);
  Loaded& l = loaded();
  loadNewestEstimator(l, node);
  Json grid = training::environment(l.config.env).feasibility_map(*l.run, node, columns, rows);
  const Loaded::EstimatorFile& f = l.estimators.at(node);
  Json j;
  j["node"] = node;
  j["version"] = f.version;
  j["checkpoint"] = fs::relative(f.path, dir_).string();
  j["threshold"] = training::maskThresholdOf(*l.run, node);
  j["columns"] = columns;
  j["rows"] = rows;
  for (auto& [key, value] : grid.items()) j[key] = std::move(value);
  return j;
}

Json RunView::mask(int node, std::span<const double> state) {
  std::lock_guard lock(mutex_);
  Loaded& l = loaded();
  loadNewestEstimator(l, node);
  Json at;
  try {
    at = training::environment(l.config.env).feasibility_mask(*l.run, node, state);
  } catch (const std::invalid_argument& e) {
    throw RequestError(e.what());  // the state asked for, not the run
  }
  Json j;
  j["node"] = node;
  j["version"] = l.estimators.at(node).version;
  j["state"] = std::vector<double>(state.begin(), state.end());
  j["threshold"] = training::maskThresholdOf(*l.run, node);
  for (auto& [key, value] : at.items()) j[key] = std::move(value);
  return j;
}

}  // namespace cbtrl::view
