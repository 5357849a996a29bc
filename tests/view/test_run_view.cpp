// The live view's JSON (RunView) on run directories made here, and the same over
// HTTP on loopback (LiveServer): what the page and scripts read.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include "cbtrl/analysis/convergence.h"
#include "cbtrl/training/run_files.h"
#include "cbtrl/training/run_setup.h"
#include "cbtrl/training/train_config.h"
#include "cbtrl/view/live_server.h"
#include "cbtrl/view/run_view.h"

// Last: <resolv.h>, which it includes, defines a macro `_res` that Eigen's headers use as a name.
#include <httplib.h>

namespace fs = std::filesystem;
using cbtrl::view::RequestError;
using cbtrl::view::RunView;
using Json = nlohmann::ordered_json;

namespace {

const std::string kSource = CBTRL_SOURCE_DIR;

fs::path freshDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("cbtrl_view_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

// A run directory as a CBTRL run of goal-reach-2d leaves it after its first rows:
// the config (tree path absolute, as runs write it), metrics.csv, an estimator checkpoint.
struct ShortRun {
  fs::path dir;
  cbtrl::training::TrainConfig config;
  std::unique_ptr<cbtrl::training::RunContext> run;

  explicit ShortRun(const std::string& name) : dir(freshDir(name)) {
    std::ifstream in(kSource + "/tests/data/cbtrl_short.yaml");
    std::string text{std::istreambuf_iterator<char>(in), {}};
    const std::string relative = "tree: ../../trees/goal_reach_2d.xml";
    text.replace(text.find(relative), relative.size(), "tree: " + kSource + "/trees/goal_reach_2d.xml");
    write(dir / "config.yaml", text);
    config = cbtrl::training::loadTrainConfig(dir / "config.yaml");
    run = cbtrl::training::makeRunContext(config);
  }
  ~ShortRun() { fs::remove_all(dir); }

  // Node 2's estimator with its own initial weights, as version `version`, in `file`.
  void estimator(std::uint64_t version, const fs::path& file, float shift = 0) {
    auto s = run->feasibility->snapshot(2);
    s.version = version;
    if (shift != 0) s.values.back() += shift;  // the last output bias: every Q moves by `shift` for one action
    fs::create_directories(file.parent_path());
    cbtrl::training::saveNetworks(file, {s});
  }
};

double maxQ(const cbtrl::rl::FeasibilityEstimator& est, const cbtrl::envs::EnvSpec& spec, double x, double y) {
  std::vector<float> obs(4), q(static_cast<std::size_t>(spec.actions));
  const double raw[4] = {x, y, 0, 0};
  for (int i = 0; i < 4; ++i) obs[i] = static_cast<float>((raw[i] - spec.observation_offset[i]) / spec.observation_scale[i]);
  est.qValues(obs, q);
  return *std::max_element(q.begin(), q.end());
}

}  // namespace

TEST(RunView, BeforeTheRunWritesItsConfigTheRunIsReportedAsNotStartedAndTheTreeAsARequestError) {
  const fs::path dir = freshDir("empty");
  RunView v(dir);
  EXPECT_FALSE(v.run()["config"].get<bool>());
  EXPECT_THROW(v.tree(), RequestError);
  EXPECT_TRUE(v.metrics()["rows"].empty());
  EXPECT_TRUE(v.processes()["processes"].empty());
  EXPECT_NE(v.processes()["note"].get<std::string>().find("live/processes.json"), std::string::npos);
  fs::remove_all(dir);
  EXPECT_THROW(RunView(dir / "missing"), std::runtime_error);
}

TEST(RunView, TheTreeHasEveryNodeInPreOrderAndEachActionNodesRegionsAsTheAnalysisFormatsThem) {
  ShortRun r("tree");
  RunView v(r.dir);
  const Json t = v.tree();
  const auto& a = *r.run->analysis;
  ASSERT_EQ(t["nodes"].size(), a.tree().nodes().size());
  EXPECT_EQ(t["nodes"][0]["kind"], "ReactiveSequence");
  int actions = 0;
  for (const auto& n : t["nodes"]) {
    const auto& node = a.tree().node(n["index"].get<int>());
    EXPECT_EQ(n["name"], node.name);
    EXPECT_EQ(n["children"].get<std::vector<int>>(), node.children);
    if (!n.contains("progression_index")) continue;
    ++actions;
    const auto& an = a.progression().at(n["progression_index"].get<std::size_t>() - 1);
    EXPECT_EQ(an.node, n["index"].get<int>());
    EXPECT_EQ(n["operating_region"], a.format(an.operating));
    EXPECT_EQ(n["convergence_set"], a.format(an.convergence));
  }
  EXPECT_EQ(actions, 2);
  EXPECT_EQ(t["progression"], Json({"Safety", "Goal"}));
  EXPECT_EQ(t["nodes"][4]["convergence_set"], "Safe");  // C_2 of goal-reach-2d: stay out of U
  const Json run = v.run();
  EXPECT_EQ(run["stages"][1]["constrained_nodes"], Json({2}));
  EXPECT_FALSE(run["finished"].get<bool>());
}

TEST(RunView, MetricsAreTheCsvsRowsAsNumbersWithEmptyFieldsNullAndARowBeingWrittenLeftOut) {
  ShortRun r("metrics");
  write(r.dir / "metrics.csv",
        "stage,controller,controller_steps,episode_return,eval_success_rate\n"
        "0,Safety,512,,\n"
        "0,Safety,1024,-12.5,0.25\n"
        "1,Goal,512,3");  // the writer is in the middle of this row
  write(r.dir / "violations.csv", "stage,controller,node,action\n1,Goal,Goal,3\n1,Goal,Goal,4\n");
  RunView v(r.dir);
  Json m = v.metrics();
  EXPECT_EQ(m["columns"].size(), 5u);
  ASSERT_EQ(m["rows"].size(), 2u);
  EXPECT_EQ(m["rows"][0], Json::parse(R"([0, "Safety", 512, null, null])"));
  EXPECT_EQ(m["rows"][1][3].get<double>(), -12.5);
  EXPECT_EQ(m["violations_by_node"]["Goal"].get<int>(), 2);
  // The row completes: the next read has it (the file changed).
  write(r.dir / "metrics.csv",
        "stage,controller,controller_steps,episode_return,eval_success_rate\n0,Safety,512,,\n0,Safety,1024,-12.5,0.25\n"
        "1,Goal,512,3,0.5\n");
  m = v.metrics();
  ASSERT_EQ(m["rows"].size(), 3u);
  EXPECT_EQ(m["rows"][2][4].get<double>(), 0.5);
}

TEST(RunView, TheFeasibilityMapIsMaxQOfTheNewestCheckpointAtEachCellCentre) {
  ShortRun r("map");
  RunView v(r.dir);
  EXPECT_THROW(v.feasibility(2, 10, 5), RequestError) << "no checkpoint yet";
  r.estimator(3, r.dir / "checkpoints" / "estimator_node2.ckpt");
  Json f = v.feasibility(2, 10, 5);
  EXPECT_EQ(f["version"].get<int>(), 3);
  EXPECT_EQ(f["checkpoint"], "checkpoints/estimator_node2.ckpt");
  ASSERT_EQ(f["values"].size(), 50u);
  const auto& est = r.run->feasibility->estimator(2);
  for (const int cell : {0, 7, 23, 49}) {
    const int row = cell / 10, column = cell % 10;
    const double expected = maxQ(est, r.run->spec, (column + 0.5) * 2.0, (row + 0.5) * 2.0);
    EXPECT_NEAR(f["values"][cell].get<double>(), expected, 1e-4) << "cell " << cell;
  }
  // The feasibility trainer's live checkpoint, newer, with another bias: the map follows it.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  r.estimator(9, r.dir / "feasibility" / "estimator_node2.ckpt", 5.0f);
  f = v.feasibility(2, 10, 5);
  EXPECT_EQ(f["version"].get<int>(), 9);
  EXPECT_EQ(f["checkpoint"], "feasibility/estimator_node2.ckpt");
  EXPECT_GT(f["min"].get<double>(), 3.0) << "one action's Q raised by 5 lifts max_u Q everywhere";

  EXPECT_THROW(v.feasibility(1, 10, 5), RequestError) << "node 1's C is the whole space: no estimator";
  EXPECT_THROW(v.feasibility(2, 0, 5), RequestError);
  EXPECT_THROW(v.feasibility(2, 10, 401), RequestError);
}

TEST(RunView, TheMaskAllowsWhatReachesTheThresholdAndRefusesAStateOffTheTask) {
  ShortRun r("mask");
  r.estimator(4, r.dir / "checkpoints" / "estimator_node2.ckpt");
  RunView v(r.dir);
  const double state[4] = {14, 2.6, 0, 1};
  const Json m = v.mask(2, state);
  ASSERT_EQ(m["actions"].size(), 25u);
  const double threshold = m["threshold"].get<double>();
  int allowed = 0;
  for (const auto& a : m["actions"]) {
    if (!m["fallback"].get<bool>()) {
      EXPECT_EQ(a["allowed"].get<bool>(), a["q"].get<double>() >= threshold - 1e-4) << a.dump();
    }
    allowed += a["allowed"].get<bool>();
    EXPECT_EQ(a["ax"].get<int>(), a["action"].get<int>() / 5 - 2);
  }
  EXPECT_EQ(m["allowed"].get<int>(), allowed);
  EXPECT_GE(allowed, 1) << "a mask never closes: it falls back to the largest Q";
  const double off[4] = {25, 2, 0, 0}, fast[4] = {5, 5, 3, 0}, nan[4] = {5, NAN, 0, 0};
  EXPECT_THROW(v.mask(2, off), RequestError);
  EXPECT_THROW(v.mask(2, fast), RequestError);
  EXPECT_THROW(v.mask(2, nan), RequestError);
  EXPECT_THROW(v.mask(2, std::span<const double>(state, 3)), RequestError);
}

TEST(RunView, AMapOfAnotherEnvironmentIsARequestErrorThatNamesIt) {
  const fs::path dir = freshDir("warehouse");
  std::ifstream in(kSource + "/tests/data/warehouse_smoke.yaml");
  std::string text{std::istreambuf_iterator<char>(in), {}};
  const auto at = text.find("tree: ");
  const auto end = text.find('\n', at);
  text.replace(at, end - at, "tree: " + kSource + "/trees/warehouse.xml");
  write(dir / "config.yaml", text);
  RunView v(dir);
  try {
    v.feasibility(2, 10, 5);
    FAIL() << "a warehouse map";
  } catch (const RequestError& e) {
    EXPECT_NE(std::string(e.what()).find("warehouse"), std::string::npos) << e.what();
  }
  EXPECT_GT(v.tree()["nodes"].size(), 5u);
  fs::remove_all(dir);
}

TEST(LiveServer, ServesThePageAndTheJsonOnLoopbackAndRefusesWritesAndBadQueries) {
  ShortRun r("http");
  r.estimator(2, r.dir / "checkpoints" / "estimator_node2.ckpt");
  cbtrl::view::ServeOptions o;
  o.port = 0;
  cbtrl::view::LiveServer server(r.dir, o);
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(server.url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/");
  httplib::Client c("127.0.0.1", server.port());
  auto page = c.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<script src=\"/view.js\">"), std::string::npos);
  for (const char* asset : {"/view.js", "/view.css"}) {
    auto a = c.Get(asset);
    ASSERT_TRUE(a) << asset;
    EXPECT_EQ(a->status, 200) << asset;
    EXPECT_GT(a->body.size(), 1000u) << asset;
  }
  auto tree = c.Get("/api/tree");
  ASSERT_TRUE(tree);
  EXPECT_EQ(tree->get_header_value("Content-Type"), "application/json");
  EXPECT_EQ(Json::parse(tree->body), RunView(r.dir).tree());
  auto map = c.Get("/api/feasibility?node=2&columns=8&rows=4");
  ASSERT_TRUE(map);
  EXPECT_EQ(map->status, 200) << map->body;
  EXPECT_EQ(Json::parse(map->body)["values"].size(), 32u);

  const auto status = [&](const std::string& path) {
    auto res = c.Get(path);
    return res ? res->status : -1;
  };
  EXPECT_EQ(status("/api/mask?node=2&x=14&y=2.6&vx=0&vy=1"), 200);
  EXPECT_EQ(status("/api/mask?node=2&x=14"), 400) << "y missing";
  EXPECT_EQ(status("/api/mask?node=2&x=1e999&y=1"), 400);
  EXPECT_EQ(status("/api/mask?node=two&x=1&y=1"), 400);
  EXPECT_EQ(status("/api/feasibility?node=7"), 400);
  EXPECT_EQ(status("/../config.yaml"), 404);
  EXPECT_EQ(status("/api/nothing"), 404);
  auto bad = c.Get("/api/mask?node=2&x=abc&y=1");
  ASSERT_TRUE(bad);
  EXPECT_EQ(Json::parse(bad->body)["error"], "x=abc is not a number");
  auto post = c.Post("/api/run", "{}", "application/json");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 405);

  // A second server cannot take the port: the error names the address.
  cbtrl::view::ServeOptions same = o;
  same.port = server.port();
  try {
    cbtrl::view::LiveServer second(r.dir, same);
    FAIL() << "two servers on one port";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(server.port())), std::string::npos) << e.what();
  }
  server.stop();
  EXPECT_FALSE(c.Get("/api/run")) << "stopped";
}
