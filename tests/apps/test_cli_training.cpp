// `cbtrl train / eval / rollout / env-info` run as a user runs them, on a tiny budget.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <chrono>
#include <thread>
#include <csignal>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "../support/run_command.h"
#include "../support/run_metrics.h"
#include "../support/tfevents_reader.h"

using cbtrl::testing::runCommand;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

const std::string kCli = CBTRL_CLI;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A CBTRL config with budgets small enough for a test (seconds); `feasibility`
// adds settings to its feasibility map.
fs::path tinyConfig(const fs::path& dir, const std::string& method, const std::string& feasibility = "") {
  fs::create_directories(dir);
  fs::path p = dir / (method + ".yaml");
  std::ofstream(p) << "method: " << method << "\ntree: " << CBTRL_SOURCE_DIR << R"(/trees/goal_reach_2d.xml
seed: 3
num_envs: 2
rollout_steps: 64
stages:
  - {controller: Safety, setup: Safety, under_tree: false, steps: 1500}
  - {controller: Goal, steps: 3000}
ppo: {batch_transitions: 512, epochs: 2, hidden: [16, 16]}
feasibility: {hidden: [16, 16], pretrain_updates: 100, updates_per_collect: 5, anneal_updates: 500)"
                   << feasibility << R"(}
evaluation: {episodes: 5, every: 1000, final_episodes: 20}
)";
  return p;
}

// metrics.csv without its wall-clock column.
std::string metricsWithoutWallTime(const fs::path& run) {
  std::istringstream in(slurp(run / "metrics.csv"));
  std::string line, out;
  while (std::getline(in, line)) {
    std::stringstream cells(line);
    std::string cell;
    for (int col = 0; std::getline(cells, cell, ','); ++col) {
      if (col != 4) out += cell + ",";
    }
    out += "\n";
  }
  return out;
}

}  // namespace

class CliTraining : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("cbtrl_cli_training_" + std::to_string(::getpid()));
    fs::remove_all(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
};

TEST_F(CliTraining, ADqnRunRecordsItsTdLossAndQValuesAndNoPpoStatistics) {
  // Before, a DQN learner's gradient steps reached no metric, and its rows carried
  // PPO's approx_kl, entropy and clip fraction as zeros.
  const fs::path run = dir / "dqn";
  const auto r =
      runCommand(kCli + " train " + tinyConfig(dir, "cbtrl").string() + " --set algorithm=dqn --quiet --out " + run.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream csv(slurp(run / "metrics.csv"));
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> header;
  for (std::stringstream h(line); std::getline(h, line, ',');) header.push_back(line);
  auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  for (const char* name : {"td_loss", "q_values", "approx_kl", "value_loss"}) ASSERT_LT(column(name), header.size()) << name;
  long with_td_loss = 0, rows = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    cells.resize(header.size());
    ++rows;
    with_td_loss += !cells[column("td_loss")].empty();
    EXPECT_EQ(cells[column("td_loss")].empty(), cells[column("q_values")].empty()) << line;
    EXPECT_TRUE(cells[column("approx_kl")].empty() && cells[column("value_loss")].empty()) << line;
  }
  EXPECT_GT(with_td_loss, rows / 2) << "most batches hold a gradient step (train_frequency 4, 128 steps a batch)";
  std::set<std::string> tags;
  for (const auto& e : fs::directory_iterator(run / "tensorboard")) {
    for (const auto& ev : cbtrl::test::readEvents(e.path())) tags.insert(ev.tag);
  }
  EXPECT_TRUE(tags.count("losses/td_loss") && tags.count("losses/q_values"));
  EXPECT_FALSE(tags.count("losses/approx_kl"));
}

TEST_F(CliTraining, TrainWritesACompleteRunDirectoryAndEvalReproducesIt) {
  const fs::path run = dir / "run";
  // --set overrides the file (repeatable) and the run's config.yaml keeps it.
  const auto r = runCommand(kCli + " train " + tinyConfig(dir, "cbtrl").string() +
                            " --set evaluation.final_episodes=12 --set ppo.learning_rate=2.5e-4 --out " + run.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(slurp(run / "config.yaml").find("learning_rate: 0.00025"), std::string::npos) << slurp(run / "config.yaml");
  EXPECT_NE(r.err.find("[Goal] steps"), std::string::npos) << "a progress line: " << r.err;
  EXPECT_NE(r.err.find("env steps/s"), std::string::npos);
  EXPECT_NE(r.out.find("run directory: " + run.string()), std::string::npos);
  for (const char* f : {"config.yaml", "metrics.csv", "train_summary.json", "eval.json", "eval.md", "checkpoints/Safety.ckpt",
                        "checkpoints/Goal.ckpt", "checkpoints/estimator_node2.ckpt"}) {
    EXPECT_TRUE(fs::exists(run / f)) << f;
  }
  const json eval = json::parse(slurp(run / "eval.json"));
  for (const char* key : {"episodes", "success_rate", "timeout_rate", "failure_rate", "steps_to_complete", "violations"}) {
    EXPECT_TRUE(eval.contains(key)) << key;
  }
  EXPECT_EQ(eval["episodes"], 12);
  EXPECT_NEAR(eval["success_rate"].get<double>() + eval["timeout_rate"].get<double>() + eval["failure_rate"].get<double>(), 1.0,
              1e-9);
  EXPECT_TRUE(eval["steps_to_complete"].contains("mean") && eval["steps_to_complete"].contains("sd"));
  EXPECT_TRUE(eval["violations"].contains("Safe"));
  const json summary = json::parse(slurp(run / "train_summary.json"));
  EXPECT_GE(summary["controllers"]["Goal"]["controller_steps"].get<long>(), 3000);
  EXPECT_GE(summary["controllers"]["Safety"]["controller_steps"].get<long>(), 1500);
  EXPECT_TRUE(summary["controllers"]["Goal"].contains("violations"));
  EXPECT_GT(summary["wall_seconds"].get<double>(), 0.0);
  const std::string header = slurp(run / "metrics.csv").substr(0, 80);
  EXPECT_EQ(header.rfind("stage,controller,env_steps,controller_steps,wall_seconds,episodes,episode_return", 0), 0u);
  // TensorBoard gets the same scalars: a violations/Goal event per metrics.csv row of the Goal stage, same values,
  // and PPO's losses under CleanRL's names.
  std::vector<fs::path> event_files;
  for (const auto& e : fs::directory_iterator(run / "tensorboard")) event_files.push_back(e.path());
  ASSERT_EQ(event_files.size(), 1u);
  std::vector<std::pair<long, double>> tb_violations;
  std::set<std::string> tags;
  for (const auto& e : cbtrl::test::readEvents(event_files.front())) {
    tags.insert(e.tag);
    if (e.tag == "violations/Goal") tb_violations.emplace_back(e.step, e.value);
  }
  for (const char* tag : {"charts/episodic_return", "charts/stage", "eval/success_rate", "losses/approx_kl", "losses/value_loss",
                          "losses/policy_loss", "losses/entropy", "losses/clipfrac", "feasibility/estimator_loss"}) {
    EXPECT_TRUE(tags.count(tag)) << tag;
  }
  EXPECT_FALSE(tags.count("losses/td_loss")) << "a PPO run has no DQN statistics";
  std::vector<std::pair<long, double>> csv_violations;
  {
    std::istringstream csv(slurp(run / "metrics.csv"));
    std::string line;
    std::getline(csv, line);
    while (std::getline(csv, line)) {
      std::vector<std::string> cells;
      std::stringstream row(line);
      for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
      if (cells.at(0) == "1") csv_violations.emplace_back(std::stol(cells.at(2)), std::stod(cells.at(8)));
    }
  }
  ASSERT_FALSE(csv_violations.empty());
  EXPECT_EQ(tb_violations, csv_violations);

  const std::string eval_cmd = kCli + " eval " + run.string() + " --episodes 15 --seed 4";
  const auto e1 = runCommand(eval_cmd), e2 = runCommand(eval_cmd);
  ASSERT_EQ(e1.exit_code, 0) << e1.err;
  EXPECT_EQ(e1.out, e2.out) << "the same checkpoints and seed give the same table";
  EXPECT_NE(e1.out.find("| method | steps to complete | success | timeout | failure | Safe viol. |"), std::string::npos);
  EXPECT_EQ(json::parse(slurp(run / "eval.json"))["episodes"], 15);
  for (const char* png : {"plots/return.png", "plots/success.png", "plots/violations.png", "plots/trajectories.png",
                          "plots/feasibility_node2.png"}) {
    EXPECT_GT(fs::file_size(run / png), 1000u) << png;
  }

  // The run's Q_Goal against the true feasibility: a table, and the same in JSON in the run.
  const auto check = runCommand(kCli + " check-estimator " + run.string() + " --episodes 4 --states 30");
  ASSERT_EQ(check.exit_code, 0) << check.err;
  EXPECT_NE(check.out.find("| visited |"), std::string::npos) << check.out;
  const json rows = json::parse(slurp(run / "estimator_check.json"))["rows"];
  ASSERT_EQ(rows.size(), 6u);
  for (const auto& row : rows) {
    EXPECT_EQ(row["actions"].get<long>(), 25 * row["states"].get<long>()) << row.dump();
    EXPECT_LE(row["allowed_infeasible"].get<long>(), row["allowed"].get<long>()) << row.dump();
  }
  // summarize reads DIR/<method>/seed*/: one run of one method.
  fs::create_directories(dir / "table" / "cbtrl");
  fs::create_symlink(run, dir / "table" / "cbtrl" / "seed3");
  fs::create_symlink(run, dir / "table" / "cbtrl" / "seed10");
  const auto table = runCommand(kCli + " summarize " + (dir / "table").string());
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("| cbtrl | 2 | "), std::string::npos) << table.out;
  EXPECT_NE(table.out.find(" | run s to 95% (seeds that reached it) | "), std::string::npos) << table.out;
  // The run's wall clock when pi_2 first met the target, from the run's start: within the run, or -1 if never.
  const auto& goal = summary["controllers"]["Goal"];
  const double to_target = goal["run_seconds_to_target"].get<double>();
  if (goal["steps_to_target"].get<long>() >= 0) {
    EXPECT_GT(to_target, summary["controllers"]["Safety"]["wall_seconds"].get<double>()) << "stage 0 came before it";
    EXPECT_LE(to_target, summary["wall_seconds"].get<double>());
  } else {
    EXPECT_EQ(to_target, -1.0);
  }
  // How many seeds met the target with no violation in pi_2's training: both or neither (the same run twice).
  const bool robust =
      json::parse(slurp(run / "eval.json"))["success_rate"].get<double>() >= summary["success_target"].get<double>() &&
      summary["controllers"]["Goal"]["violations"].get<long>() == 0;
  EXPECT_NE(table.out.find(std::string(" | ") + (robust ? "2/2" : "0/2") + " | "), std::string::npos) << table.out;
  EXPECT_EQ(json::parse(slurp(run / "eval.json"))["with_pc"], true) << "CBTRL is evaluated with its own masks";
  const auto pc = runCommand(kCli + " eval " + run.string() + " --episodes 15 --seed 4 --with-pc");
  ASSERT_EQ(pc.exit_code, 0) << pc.err;
  EXPECT_EQ(pc.out, e1.out) << "--with-pc is CBTRL's own evaluation";
  EXPECT_FALSE(fs::exists(run / "eval_with_pc.json"));
}

TEST_F(CliTraining, ASeededRunReproducesItsNumbers) {
  const fs::path config = tinyConfig(dir, "bt_penalty");
  ASSERT_EQ(runCommand(kCli + " train " + config.string() + " --quiet --out " + (dir / "a").string()).exit_code, 0);
  ASSERT_EQ(runCommand(kCli + " train " + config.string() + " --quiet --out " + (dir / "b").string()).exit_code, 0);
  EXPECT_EQ(metricsWithoutWallTime(dir / "a"), metricsWithoutWallTime(dir / "b"));
  EXPECT_EQ(slurp(dir / "a" / "eval.json"), slurp(dir / "b" / "eval.json"));
  // The estimators train on a thread of their own, running ahead (BT-Penalty never
  // masks while training): the same numbers as one thing at a time.
  const fs::path serial = tinyConfig(dir / "serial", "bt_penalty", ", concurrent: false");
  ASSERT_EQ(runCommand(kCli + " train " + serial.string() + " --quiet --out " + (dir / "s").string()).exit_code, 0);
  EXPECT_EQ(metricsWithoutWallTime(dir / "a"), metricsWithoutWallTime(dir / "s"));
  EXPECT_EQ(slurp(dir / "a" / "checkpoints" / "estimator_node2.ckpt"), slurp(dir / "s" / "checkpoints" / "estimator_node2.ckpt"));
  EXPECT_EQ(slurp(dir / "a" / "eval.json"), slurp(dir / "s" / "eval.json"));
  // violations.csv: one row per training violation that train_summary.json counts.
  const json summary = json::parse(slurp(dir / "a" / "train_summary.json"));
  long counted = 0;
  for (const auto& [name, c] : summary["controllers"].items()) counted += c["violations"].get<long>();
  ASSERT_GT(counted, 0) << "the tiny BT-Penalty run is expected to leave C_Goal";
  std::ifstream csv(dir / "a" / "violations.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line, "stage,controller,env_steps,episode,step,node,action,mask_fallback,blamed,obs_x,obs_y,obs_vx,obs_vy");
  long rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    EXPECT_NE(line.find(",Goal,"), std::string::npos) << line;
    EXPECT_NE(line.find(",Safe,"), std::string::npos) << "blamed: " << line;
  }
  EXPECT_EQ(rows, counted);
  // "w. pc" is another evaluation of the same run: the plain one is kept.
  const std::string plain = slurp(dir / "a" / "eval.json");
  EXPECT_EQ(json::parse(plain)["with_pc"], false);
  const auto pc = runCommand(kCli + " eval " + (dir / "a").string() + " --episodes 10 --with-pc");
  ASSERT_EQ(pc.exit_code, 0) << pc.err;
  EXPECT_EQ(json::parse(slurp(dir / "a" / "eval_with_pc.json"))["with_pc"], true);
  EXPECT_EQ(slurp(dir / "a" / "eval.json"), plain);
  EXPECT_NE(pc.out.find("bt_penalty w. pc"), std::string::npos);
  const auto other = runCommand(kCli + " train " + config.string() + " --quiet --seed 4 --out " + (dir / "c").string());
  ASSERT_EQ(other.exit_code, 0);
  EXPECT_NE(metricsWithoutWallTime(dir / "a"), metricsWithoutWallTime(dir / "c"));
}

TEST_F(CliTraining, KeepBestEndsTheStageWithItsBestEvaluatedPolicy) {
  const fs::path config = tinyConfig(dir, "cbtrl");
  std::string text = slurp(config);
  text.replace(text.find("final_episodes: 20}"), 19, "final_episodes: 20, keep_best: true}");
  std::ofstream(config) << text;
  ASSERT_EQ(runCommand(kCli + " train " + config.string() + " --quiet --out " + (dir / "k").string()).exit_code, 0);
  EXPECT_NE(slurp(dir / "k" / "config.yaml").find("keep_best: true"), std::string::npos);
  // The best periodic evaluation of the Goal stage, and the first time it was made.
  const auto best = cbtrl::testing::bestEvaluation((dir / "k" / "metrics.csv").string(), "Goal");
  ASSERT_GE(best.controller_steps, 0) << "the Goal stage was evaluated";
  const json kept = json::parse(slurp(dir / "k" / "train_summary.json"))["controllers"]["Goal"]["kept_best"];
  EXPECT_DOUBLE_EQ(kept["eval_success"].get<double>(), best.success);
  EXPECT_EQ(kept["controller_steps"].get<long>(), best.controller_steps);
}

TEST_F(CliTraining, BadConfigsAndRunsAreNamedErrors) {
  fs::create_directories(dir);
  std::ofstream(dir / "bad.yaml")
      << "method: cbtrl\ntree: trees/goal_reach_2d.xml\nstages: [{controller: Goal}]\nppo: {epoch: 3}\n";
  auto r = runCommand(kCli + " train " + (dir / "bad.yaml").string() + " --out " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("ppo.epoch is not a known setting"), std::string::npos) << r.err;
  // An override is checked like the file's keys, and named.
  r = runCommand(kCli + " train " + tinyConfig(dir, "cbtrl").string() + " --set ppo.gamma=2 --out " + (dir / "y").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--set ppo.gamma must be in (0, 1], not 2"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "y" / "metrics.csv")) << "nothing ran";
  fs::create_directories(dir / "empty");
  r = runCommand(kCli + " eval " + (dir / "empty").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("config.yaml"), std::string::npos) << r.err;
  r = runCommand(kCli + " check-estimator " + (dir / "empty").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cbtrl check-estimator:"), std::string::npos) << r.err;
}

// The paper's prior dataset: a BTRL run saves every transition it collected, and a
// CBTRL run adds that log to its feasibility dataset before its first stage.
TEST_F(CliTraining, ACbtrlRunTrainsItsFirstEstimatorOnABtrlRunsSavedDataset) {
  const fs::path btrl = tinyConfig(dir / "b", "btrl", ", save_dataset: true");
  auto r = runCommand(kCli + " train " + btrl.string() + " --quiet --out " + (dir / "btrl").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path log = dir / "btrl" / "feasibility" / "transitions.log";
  ASSERT_TRUE(fs::exists(log));
  const json btrl_summary = json::parse(slurp(dir / "btrl" / "train_summary.json"));
  const auto log_bytes = fs::file_size(log);

  const fs::path cbtrl = tinyConfig(dir / "c", "cbtrl", ", prior_dataset: " + log.string());
  r = runCommand(kCli + " train " + cbtrl.string() + " --quiet --out " + (dir / "cbtrl").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(slurp(dir / "cbtrl" / "train_summary.json"));
  ASSERT_TRUE(summary.contains("prior_dataset")) << summary.dump();
  EXPECT_EQ(summary["prior_dataset"]["transitions"].get<long>(), btrl_summary["env_steps"].get<long>())
      << "every transition BTRL collected (its evaluations are not training data)";
  EXPECT_EQ(summary["prior_dataset"]["torn_bytes"].get<long>(), 0);
  EXPECT_TRUE(summary["prior_dataset"]["identity_checked"].get<bool>()) << "the log names its environment and transform";
  EXPECT_EQ(fs::file_size(log), log_bytes) << "the prior is read, never written";
  EXPECT_FALSE(fs::exists(dir / "cbtrl" / "feasibility" / "transitions.log")) << "save_dataset is off by default";

  // The CBTRL run's masks against the violations in BTRL's data: every violating
  // transition the BTRL run counted while it trained is found in its log.
  r = runCommand(kCli + " check-estimator " + (dir / "cbtrl").string() + " --dataset " + log.string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json foresight = json::parse(slurp(dir / "cbtrl" / "mask_foresight.json"));
  EXPECT_EQ(foresight["transitions"].get<long>(), btrl_summary["env_steps"].get<long>());
  long found = 0, counted = 0;
  for (const auto& n : foresight["nodes"]) found += n["violations"].get<long>();
  for (const auto& c : btrl_summary["controllers"]) counted += c["violations"].get<long>();
  EXPECT_EQ(found, counted);
  EXPECT_GT(counted, 0) << "the set-up: BTRL violated";

  // A missing prior is a named error.
  tinyConfig(dir / "c", "cbtrl", ", prior_dataset: " + (dir / "nope.log").string());
  r = runCommand(kCli + " train " + cbtrl.string() + " --quiet --out " + (dir / "bad").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nope.log: no such transition log"), std::string::npos) << r.err;

  // Another environment's dataset is refused before any of it is read, with what differs.
  r = runCommand(kCli + " train " + std::string(CBTRL_SOURCE_DIR) + "/tests/data/warehouse_smoke.yaml --set method=cbtrl" +
                 " --set feasibility.prior_dataset=" + log.string() + " --quiet --out " + (dir / "wh").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("transitions.log: not this run's data: environment is goal_reach_2d, not warehouse"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "wh" / "metrics.csv")) << "nothing ran";
}

// The warehouse through the whole pipeline: the shared Move controller trains in
// two stages, each masked and accounted by its own node; SelectNewItem is scripted;
// evaluation runs on the evaluation layout. A tiny budget: this checks the wiring.
TEST_F(CliTraining, TheWarehousePipelineRunsItsFourStagesWithASharedMoveController) {
  const std::string config = std::string(CBTRL_SOURCE_DIR) + "/tests/data/warehouse_smoke.yaml";
  const auto r = runCommand(kCli + " train " + config + " --quiet --out " + (dir / "wh").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(slurp(dir / "wh" / "train_summary.json"));
  for (const char* key : {"Move/MoveToItem", "Grasp", "Move/MoveToGoal", "Place"}) {
    ASSERT_TRUE(summary["controllers"].contains(key)) << key << " in " << summary["controllers"].dump();
    EXPECT_GE(summary["controllers"][key]["controller_steps"].get<long>(), 512) << key;
  }
  // Move is trained again after its first stage: that stage's set-up is evaluated once more at the end.
  for (const char* key : {"Move/MoveToItem", "Grasp", "Move/MoveToGoal", "Place"}) {
    EXPECT_EQ(summary["controllers"][key]["setup_eval"]["episodes"], 4) << key;
    EXPECT_EQ(summary["controllers"][key]["setup_eval"].contains("at_end"), std::string(key) == "Move/MoveToItem") << key;
  }
  EXPECT_NE(slurp(dir / "wh" / "config.yaml").find("rehearse: [MoveToItem]"), std::string::npos);
  const json eval = json::parse(slurp(dir / "wh" / "eval.json"));
  EXPECT_EQ(eval["episodes"], 1);
  for (const char* condition : {"Safe", "HaveItem", "AtGoal", "NearItem"})
    EXPECT_TRUE(eval["violations"].contains(condition)) << condition;
  // Where the episode ended: one node, its one episode; the steps' shares sum to 100%.
  ASSERT_TRUE(eval.contains("by_node")) << eval.dump();
  double pct = 0;
  int ended = 0;
  for (const auto& [node, v] : eval["by_node"].items()) {
    pct += v["steps_pct"].get<double>();
    ended += v["ended_success"].get<int>() + v["ended_timeout"].get<int>() + v["ended_failure"].get<int>();
  }
  EXPECT_NEAR(pct, 100.0, 1e-6);
  EXPECT_EQ(ended, 1);
  // cbtrl summarize's warehouse table carries it over.
  fs::create_directories(dir / "table" / "cbtrl");
  fs::copy(dir / "wh", dir / "table" / "cbtrl" / "seed1", fs::copy_options::recursive);
  const auto table = runCommand(kCli + " summarize " + (dir / "table").string());
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("| method | node | % of steps |"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("| cbtrl | " + eval["by_node"].begin().key() + " | "), std::string::npos) << table.out;
  // Where the episode began: its one row in eval_episodes.csv puts all of the
  // episodes in one bin of the start's distance from the forklift's route.
  const std::string episodes = slurp(dir / "wh" / "eval_episodes.csv");
  EXPECT_EQ(std::count(episodes.begin(), episodes.end(), '\n'), 2) << episodes;
  EXPECT_EQ(episodes.rfind("episode,outcome,steps,end_node,return,violations,start_base_x,start_base_y,", 0), 0u) << episodes;
  ASSERT_NE(table.out.find("| method | start from the route | % of episodes |"), std::string::npos) << table.out;
  int bins = 0, full = 0;
  for (const char* bin : {"< 3.7 m", "3.7 – 5.3 m", "5.3 – 8 m", "≥ 8 m"}) {
    const std::string head = "| cbtrl | " + std::string(bin) + " | ";
    const std::size_t at = table.out.find(head);
    if (at == std::string::npos) continue;
    ++bins;
    full += table.out.substr(at + head.size()).rfind("100.0 ± 0.0 |", 0) == 0;
  }
  EXPECT_EQ(bins, 4) << table.out;
  EXPECT_EQ(full, 1) << table.out;
  // A cell that is no number is an error naming the file, the line and the column.
  std::istringstream rows(episodes);
  std::string header, first;
  std::getline(rows, header);
  std::getline(rows, first);
  std::vector<std::string> cells;
  std::stringstream split(first);
  for (std::string c; std::getline(split, c, ',');) cells.push_back(c);
  ASSERT_GT(cells.size(), 6u);
  cells[6] = "x";  // start_base_x
  std::string broken = header + "\n";
  for (std::size_t i = 0; i < cells.size(); ++i) broken += (i ? "," : "") + cells[i];
  broken += "\n";
  std::ofstream(dir / "table" / "cbtrl" / "seed1" / "eval_episodes.csv") << broken;
  const auto bad_table = runCommand(kCli + " summarize " + (dir / "table").string());
  EXPECT_EQ(bad_table.exit_code, 1);
  EXPECT_NE(bad_table.err.find("eval_episodes.csv:2: start_base_x 'x' is not a number"), std::string::npos) << bad_table.err;
  EXPECT_TRUE(fs::exists(dir / "wh" / "checkpoints" / "Move.ckpt"));
  EXPECT_NE(slurp(dir / "wh" / "config.yaml").find("node: MoveToGoal"), std::string::npos);
  EXPECT_NE(slurp(dir / "wh" / "config.yaml").find("SelectNewItem: 1562"), std::string::npos);
  // A node that is not the controller's is a named error.
  fs::create_directories(dir);
  std::string text = slurp(config);
  text.replace(text.find("node: MoveToGoal"), 16, "node: Grasp");
  text.replace(text.find("../../trees/warehouse.xml"), 25, std::string(CBTRL_SOURCE_DIR) + "/trees/warehouse.xml");
  std::ofstream(dir / "bad_node.yaml") << text;
  const auto bad = runCommand(kCli + " train " + (dir / "bad_node.yaml").string() + " --quiet --out " + (dir / "bad").string());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("'Grasp' is not a node of controller 'Move'"), std::string::npos) << bad.err;
}

TEST(CliRollout, ReplaysActionsFromTheStartState) {
  const fs::path actions = fs::temp_directory_path() / "cbtrl_rollout_actions.txt";
  std::ofstream(actions) << "12\n24\n\n# a comment\n0\n";
  const auto r = runCommand(kCli + " rollout --env goal_reach_2d --seed 7 --actions " + actions.string() + " --tree " +
                            CBTRL_SOURCE_DIR + "/trees/goal_reach_2d.xml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "t,x,y,vx,vy,action,reward,terminated,truncated,active");
  EXPECT_NE(lines[1].find(",1,"), std::string::npos) << "the start state has y = 1: " << lines[1];
  EXPECT_NE(lines[1].find(",,,0,0,Goal"), std::string::npos) << "t = 0: empty action and reward: " << lines[1];
  EXPECT_EQ(lines[2].rfind("1,", 0), 0u);
  EXPECT_NE(lines[3].find(",24,"), std::string::npos);
  // Row 2 follows from row 1 by the spec's dynamics (action 24: +2, +2 m/s^2).
  auto cells = [](const std::string& l) {
    std::vector<double> v;
    std::stringstream s(l);
    std::string c;
    for (int i = 0; i < 5 && std::getline(s, c, ','); ++i) v.push_back(std::stod(c));
    return v;
  };
  const auto a = cells(lines[2]), b = cells(lines[3]);
  // columns: t, x, y, vx, vy
  EXPECT_NEAR(b[3], std::clamp(a[3] + 0.4, -1.5, 1.5), 1e-6);
  EXPECT_NEAR(b[4], std::clamp(a[4] + 0.4, -1.5, 1.5), 1e-6);
  EXPECT_NEAR(b[1], a[1] + b[3] * 0.2, 1e-3);
  EXPECT_NEAR(b[2], a[2] + b[4] * 0.2, 1e-3);
  std::ofstream(actions) << "12\n25\n";
  const auto bad = runCommand(kCli + " rollout --env goal_reach_2d --seed 7 --actions " + actions.string() + " --tree " +
                              CBTRL_SOURCE_DIR + "/trees/goal_reach_2d.xml");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find(":2: '25' is not an action index in [0, 25)"), std::string::npos) << bad.err;
  fs::remove(actions);
}

TEST(CliEnvInfo, DescribesGoalReach2d) {
  const auto r = runCommand(kCli + " env-info goal_reach_2d --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["observation_size"], 4);
  EXPECT_EQ(j["observation_names"], json::array({"x", "y", "vx", "vy"}));
  EXPECT_EQ(j["actions"], 25);
  EXPECT_EQ(j["conditions"], json::array({"Safe", "AtGoal"}));
  EXPECT_NE(j["action_decoding"].get<std::string>().find("a / 5 - 2"), std::string::npos);
  EXPECT_EQ(runCommand(kCli + " env-info nowhere").exit_code, 1);
}

namespace {
// `cbtrl train CONFIG ARGS --out RUN`, interrupted with SIGINT once its log (`log`)
// shows `marker`. Returns its exit code, or -2 if the marker never came within 2 minutes.
int trainAndInterruptAt(const fs::path& config, const std::string& args, const fs::path& run, const fs::path& log,
                        const std::string& marker) {
  const fs::path pid_file = log.string() + ".pid";
  // exec keeps the pid written.
  const std::string cmd = "sh -c 'echo $$ > " + pid_file.string() + "; exec " + kCli + " train " + config.string() + " " + args +
                          " --out " + run.string() + "' > " + log.string() + " 2>&1";
  int code = -1;
  std::thread trainer([&] {
    const int status = std::system(cmd.c_str());
    code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  });
  bool interrupted = false;
  for (int i = 0; i < 600 && !interrupted; ++i) {  // up to 2 minutes
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    if (slurp(log).find(marker) == std::string::npos) continue;
    ::kill(std::stoi(slurp(pid_file)), SIGINT);
    interrupted = true;
  }
  trainer.join();
  return interrupted ? code : -2;
}
}  // namespace

TEST_F(CliTraining, CtrlCInTheFinalEvaluationEndsItAtOnceWithEveryStageSaved) {
  // 10^8 final episodes would take hours: the signal must end them, not wait.
  const fs::path run = dir / "stopped-eval", log = dir / "eval.log";
  fs::create_directories(dir);
  const int code = trainAndInterruptAt(tinyConfig(dir, "cbtrl"), "--set evaluation.final_episodes=100000000", run, log,
                                       "final evaluation: 100000000 episodes");
  ASSERT_NE(code, -2) << "the final evaluation never began: " << slurp(log);
  EXPECT_EQ(code, 130) << slurp(log);
  EXPECT_NE(slurp(log).find("cbtrl train: interrupted in the final evaluation; every stage is done"), std::string::npos)
      << slurp(log);
  EXPECT_FALSE(fs::exists(run / "eval.json"));
  EXPECT_FALSE(fs::exists(run / "train_summary.json"));
  EXPECT_FALSE(fs::exists(run / "interrupted.json")) << "no stage was cut";
  const auto e = runCommand(kCli + " eval " + run.string() + " --episodes 4");
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_EQ(json::parse(slurp(run / "eval.json"))["episodes"].get<int>(), 4);
}

TEST_F(CliTraining, CtrlCEndsATrainingAfterTheBatchInHandAndItsCheckpointsSayTheyArePartial) {
  // A Goal stage far longer than the test waits.
  const fs::path run = dir / "interrupted", log = dir / "train.log";
  fs::create_directories(dir);
  const int code = trainAndInterruptAt(tinyConfig(dir, "cbtrl"), "--set stages[1].steps=100000000", run, log, "[Goal] steps");
  ASSERT_NE(code, -2) << "the Goal stage never started: " << slurp(log);
  EXPECT_EQ(code, 130) << slurp(log);
  EXPECT_NE(slurp(log).find("cbtrl train: interrupted in stage 1 (Goal) at "), std::string::npos) << slurp(log);
  const json at = json::parse(slurp(run / "interrupted.json"));
  EXPECT_EQ(at["stage"].get<int>(), 1);
  EXPECT_LT(at["controller_steps"].get<long>(), 100000000);
  EXPECT_FALSE(fs::exists(run / "eval.json")) << "no final evaluation";
  const auto e = runCommand(kCli + " eval " + run.string() + " --episodes 4");
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_NE(e.err.find("was interrupted in stage 1 (Goal)"), std::string::npos) << e.err;
  EXPECT_EQ(json::parse(slurp(run / "eval.json"))["interrupted"]["stage_name"].get<std::string>(), "Goal");
}
