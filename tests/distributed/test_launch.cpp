// The distributed system end to end: `cbtrl launch` starts a learner, a
// feasibility trainer and two actors as separate processes on real Fast DDS
// (shared memory + UDP on 127.0.0.1) on a domain of this test's own.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <future>
#include <string>
#include <set>
#include <thread>
#include <tuple>

#include <nlohmann/json.hpp>

#include "../support/tfevents_reader.h"
#include "../support/delivery_checks.h"
#include "../support/run_metrics.h"
#include "cbtrl/distributed/launcher.h"
#include "cbtrl/distributed/process.h"
#include "cbtrl/feasibility/transition_log.h"
#include "cbtrl/training/run_files.h"
#include "cbtrl/training/run_setup.h"
#include "cbtrl/transport/transport.h"

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

// 210..229: clear of the transport tests' 10..209, so that the suites can run together.
// A domain of its own for each test (210 + k; the loopback tests use 10..209).
// Derived from pids, two tests ctest ran at once once shared one: the DQN test's
// actor received the PPO test's weights and the PPO test hung. Each run is now in a
// partition of its own as well (its run id), so a shared domain is harmless to the
// run; the shared-memory check below still needs the domain to itself. Taken:
// 210-224 here, 225 Security.ASecuredRun..., 226 LiveView, 7 MultiHost.
int testDomain(int k) { return 210 + k; }

nlohmann::json readJson(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error("missing " + p.string());
  return nlohmann::json::parse(in);
}

fs::path freshDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("cbtrl-launch-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

// Runs a command, returns its exit code; its output goes to `log`.
int run(const std::string& command, const fs::path& log) {
  const int status = std::system((command + " > " + log.string() + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

// Shared-memory port segments of a domain's participants (Fast DDS names them by port).
std::vector<std::string> shmPortSegments(int domain) {
  std::vector<std::string> found;
  const int base = 7400 + 250 * domain;
  for (const auto& e : fs::directory_iterator("/dev/shm")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("fastrtps_port", 0) != 0) continue;
    const int port = std::atoi(name.c_str() + 13);
    if (port >= base && port < base + 250) found.push_back(name);
  }
  return found;
}

// For the tests of delivery and restarts, not of learning: little of it (the
// actor-restart test took 22 s alone under ASan with the full short config).
const std::string kLittleLearning =
    " --set evaluation.final_episodes=5 --set ppo.epochs=2 --set feasibility.pretrain_updates=200"
    " --set feasibility.updates_per_collect=5";

// Lines of the launch's metrics.csv so far (its header included).
long metricsRows(const fs::path& dir) {
  std::ifstream metrics(dir / "metrics.csv");
  long rows = 0;
  for (std::string line; std::getline(metrics, line);) ++rows;
  return rows;
}

// Runs the launch `cmd` (its output in `log`) and, every `every` for at most
// `limit`, asks `act` whether the moment it waits for has come; `act` signals or
// kills what the test needs then and returns true, or returns false to wait on.
// Returns the launch's exit code and whether `act` ever acted.
struct LaunchOutcome {
  int code = -1;
  bool acted = false;
};
LaunchOutcome launchActingOnce(const std::string& cmd, const fs::path& log, std::chrono::milliseconds every,
                               std::chrono::seconds limit, const std::function<bool()>& act) {
  LaunchOutcome outcome;
  std::thread launcher([&] { outcome.code = run(cmd, log); });
  for (const auto deadline = std::chrono::steady_clock::now() + limit;
       std::chrono::steady_clock::now() < deadline && !outcome.acted;) {
    std::this_thread::sleep_for(every);
    outcome.acted = act();
  }
  launcher.join();
  return outcome;
}

// The pid of the launch's process `name`, as its launch.json says now.
pid_t launchedPid(const fs::path& dir, const std::string& name) {
  return readJson(dir / "launch.json")["processes"][name]["pid"].get<pid_t>();
}

// An `act` for launchActingOnce: once the launch in `dir` has written `rows` lines
// of metrics.csv, kills its process `name` with SIGKILL and keeps launch.json as
// it was then in `launch`.
std::function<bool()> killOnceMetricsHave(const fs::path& dir, int rows, const std::string& name, nlohmann::json& launch) {
  return [&dir, rows, name, &launch] {
    if (!fs::exists(dir / "launch.json") || !fs::exists(dir / "metrics.csv") || metricsRows(dir) < rows) return false;
    launch = readJson(dir / "launch.json");
    ::kill(launch["processes"][name]["pid"].get<pid_t>(), SIGKILL);
    return true;
  };
}

// An `act` that sends SIGINT to the launcher whose pid `pid_file` holds once `ready()`.
std::function<bool()> interruptWhen(const fs::path& pid_file, std::function<bool()> ready) {
  return [&pid_file, ready = std::move(ready)] {
    if (!fs::exists(pid_file) || !ready()) return false;
    ::kill(std::stoi(slurp(pid_file)), SIGINT);
    return true;
  };
}

}  // namespace

TEST(Launch, TrainsAndEveryPublishedBatchReachesTheLearnerAndTheTrainerExactlyOnce) {
  const fs::path dir = freshDir("run");
  const int domain = testDomain(0);
  // The overrides reach every process: an actor with 8 environments would send
  // environment indices the learner's and the trainer's gates refuse for 4
  // (rollout_steps doubled: the same 512-transition batches, as many collects).
  const std::string cmd = std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short.yaml --actors 2 --domain " + std::to_string(domain) +
                          " --set num_envs=4 --set rollout_steps=128 --set evaluation.final_episodes=30 --out " + dir.string();
  const fs::path log = dir.string() + ".log";
  ASSERT_EQ(run(cmd, log), 0) << slurp(log);
  EXPECT_NE(slurp(dir / "config.yaml").find("num_envs: 4"), std::string::npos);

  // The run directory of `cbtrl train`, plus the distributed system's own records.
  for (const char* f : {"config.yaml",
                        "metrics.csv",
                        "train_summary.json",
                        "eval.json",
                        "eval.md",
                        "plots/return.png",
                        "plots/success.png",
                        "plots/violations.png",
                        "plots/trajectories.png",
                        "plots/feasibility_node2.png",
                        "checkpoints/Safety.ckpt",
                        "checkpoints/Goal.ckpt",
                        "checkpoints/estimator_node2.ckpt",
                        "feasibility/transitions.log",
                        "delivery/learner.json",
                        "delivery/feasibility.json",
                        "actors/actor-0.json",
                        "actors/actor-1.json",
                        "logs/learner.log",
                        "launch.json"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  const auto summary = readJson(dir / "train_summary.json");
  EXPECT_GE(summary["controllers"]["Safety"]["controller_steps"].get<long>(), 16000);
  EXPECT_GE(summary["controllers"]["Goal"]["controller_steps"].get<long>(), 16000);
  EXPECT_EQ(readJson(dir / "eval.json")["episodes"].get<int>(), 30);
  // Each process's CPU time, for telling which one a run waited on.
  const auto launch = readJson(dir / "launch.json");
  for (const char* p : {"learner", "feasibility", "actor-0", "actor-1"}) {
    EXPECT_GT(launch["processes"][p].value("cpu_seconds", 0.0), 0.0) << p << ": " << launch.dump();
  }

  const auto learner = readJson(dir / "delivery/learner.json");
  const auto trainer = readJson(dir / "delivery/feasibility.json");
  std::map<std::string, nlohmann::json> actors;
  for (const std::string actor : {"actor-0", "actor-1"}) actors[actor] = readJson(dir / "actors" / (actor + ".json"));
  cbtrl::testing::expectEveryBatchOnce(learner, trainer, actors);
  for (const auto& [actor, a] : actors) {
    EXPECT_GT(a["batches_published"].get<long>(), 10) << actor;
    for (const auto* consumer : {&learner, &trainer}) {
      // New versions reached every actor: its transitions were acted with them.
      EXPECT_GE((*consumer)["actors"][actor]["max_policy_version_used"].get<long>(), 4) << actor;
      EXPECT_GE((*consumer)["actors"][actor]["max_estimator_version_used"].get<long>(), 2) << actor;
    }
    EXPECT_GE(a["policy_versions_used"].size(), 5u) << actor << ": policy versions advance";
  }

  // violations.csv as `cbtrl train` writes it, merged from the actors' own files:
  // one row per violation that train_summary.json counts, each naming its actor.
  long counted = 0;
  for (const auto& [name, c] : summary["controllers"].items()) counted += c["violations"].get<long>();
  long rows = 0;
  if (std::ifstream csv(dir / "violations.csv"); csv) {
    std::string line;
    ASSERT_TRUE(std::getline(csv, line));
    EXPECT_EQ(line.rfind("actor,stage,controller,env_steps,episode,step,node,action,mask_fallback,blamed,obs_x,", 0), 0u) << line;
    for (; std::getline(csv, line); ++rows) {
      EXPECT_TRUE(line.starts_with("actor-0,") || line.starts_with("actor-1,")) << line;
    }
  }
  EXPECT_EQ(rows, counted) << "violations.csv against train_summary.json";

  // The run directory is a run like any other: `cbtrl eval` reads it.
  const fs::path eval_log = dir / "eval.log";
  EXPECT_EQ(run(std::string(CBTRL_CLI) + " eval " + dir.string() + " --episodes 5 --with-pc", eval_log), 0) << slurp(eval_log);
  const auto left = shmPortSegments(domain);
  EXPECT_TRUE(left.empty()) << "shared-memory segments left behind, e.g. /dev/shm/" << (left.empty() ? "" : left.front());
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(Launch, DqnActorsArePacedByTheLearnersVersionsAndTheKeptBestPolicyComesBackWithItsEstimator) {
  // DQN makes a version per batch it consumes; an actor collects its share of one
  // single-process collect per version. Unpaced, the actors ran 14 times ahead of
  // the learner (every extra transition is published and stored, never learned).
  // The config also keeps the Goal stage's best policy (evaluation.keep_best).
  const fs::path dir = freshDir("dqn");
  const int domain = testDomain(1);
  const std::string cmd = std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short_dqn.yaml --actors 2 --domain " + std::to_string(domain) + " --out " +
                          dir.string();
  const fs::path log = dir.string() + ".log";
  ASSERT_EQ(run(cmd, log), 0) << slurp(log);
  const auto summary = readJson(dir / "train_summary.json");
  long learned_from = 0;  // transitions of the batches the learner learned from, every controller's steps
  for (const char* c : {"Safety", "Goal"}) {
    EXPECT_GE(summary["controllers"][c]["controller_steps"].get<long>(), 6144) << c;
    learned_from += summary["controllers"][c]["env_steps"].get<long>();
  }
  long published = 0;
  for (const char* actor : {"actor-0", "actor-1"}) {
    published += readJson(dir / "actors" / (std::string(actor) + ".json"))["transitions_published"].get<long>();
  }
  // Slack, per stage: each actor's batch in flight when the budget is reached and
  // the next one the pacing allows, and one more for the stage's last version
  // (batches of 8 envs x 64 steps). Counted against the learner's controller steps
  // instead, the Goal stage's steps of the frozen Safety controller made this
  // bound depend on how often pi_2 entered U (a failure in CI: 18944 published for
  // 12424 controller steps).
  EXPECT_LE(published, learned_from + 2 * (2 * 2 + 1) * 512) << "published " << published << ", learned from " << learned_from;

  // keep_best: the stage's first best periodic evaluation is the one kept, and the
  // estimator that masked it went back through the feasibility trainer: the
  // learner's final estimator (its checkpoint, the final evaluation's mask) is the
  // trainer's last version, byte for byte.
  const auto best = cbtrl::testing::bestEvaluation((dir / "metrics.csv").string(), "Goal");
  ASSERT_GE(best.controller_steps, 0) << "the Goal stage was evaluated";
  const auto kept = summary["controllers"]["Goal"]["kept_best"];
  EXPECT_DOUBLE_EQ(kept["eval_success"].get<double>(), best.success) << summary.dump();
  EXPECT_EQ(kept["controller_steps"].get<long>(), best.controller_steps);
  EXPECT_NE(slurp(dir / "logs" / "feasibility.log").find("set back to the one that masked the best policy"), std::string::npos)
      << slurp(dir / "logs" / "feasibility.log");
  const std::string learner_q = slurp(dir / "checkpoints" / "estimator_node2.ckpt");
  EXPECT_FALSE(learner_q.empty());
  EXPECT_EQ(learner_q, slurp(dir / "feasibility" / "estimator_node2.ckpt"));
  EXPECT_TRUE(shmPortSegments(domain).empty());
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(Launch, AProcessThatDiesIsNamedAndEveryOtherIsStoppedAndNothingIsLeftBehind) {
  const fs::path dir = freshDir("kill");
  const int domain = testDomain(2);
  // The full-size config: long enough to kill an actor in the middle.
  const std::string cmd = std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR +
                          "/configs/goal_reach_2d/cbtrl.yaml --actors 2 --domain " + std::to_string(domain) + " --out " +
                          dir.string();
  const fs::path log = dir.string() + ".log";
  nlohmann::json launch;  // once actor-1 is publishing, it is killed
  const LaunchOutcome o = launchActingOnce(cmd, log, 100ms, 60s, killOnceMetricsHave(dir, 5, "actor-1", launch));
  ASSERT_TRUE(o.acted) << "the run never started: " << slurp(log);
  EXPECT_EQ(o.code, 1) << slurp(log);
  const std::string out = slurp(log);
  EXPECT_NE(out.find("actor-1 (cbtrl-actor, pid"), std::string::npos) << out;
  EXPECT_NE(out.find("killed by signal 9"), std::string::npos) << out;
  for (const auto& [name, p] : launch["processes"].items()) {
    EXPECT_NE(::kill(p["pid"].get<pid_t>(), 0), 0) << name << " is still running";
  }
  const auto left = shmPortSegments(domain);
  EXPECT_TRUE(left.empty()) << "shared-memory segments left behind, e.g. /dev/shm/" << (left.empty() ? "" : left.front());
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(Launch, CtrlCInAStageStopsEveryProcessAndTheRunSaysItsCheckpointsArePartial) {
  const fs::path dir = freshDir("interrupt");
  const int domain = testDomain(8);
  const fs::path pid_file = dir.string() + ".pid";
  // exec: the pid written is the launcher's. The Goal stage is far longer than the test waits.
  const std::string cmd =
      "sh -c 'echo $$ > " + pid_file.string() + "; exec " + CBTRL_CLI + " launch " + CBTRL_SOURCE_DIR +
      "/tests/data/cbtrl_short.yaml --actors 2 --domain " + std::to_string(domain) +
      " --set stages[0].steps=4096 --set stages[1].steps=10000000 --set feasibility.pretrain_updates=50 --out " + dir.string() +
      "'";
  const fs::path log = dir.string() + ".log";
  const LaunchOutcome o = launchActingOnce(cmd, log, 200ms, 120s, interruptWhen(pid_file, [&] {
                                             if (slurp(dir / "logs" / "learner.log").find("stage 1 (Goal") == std::string::npos)
                                               return false;
                                             std::this_thread::sleep_for(1s);  // into the stage
                                             return true;
                                           }));
  ASSERT_TRUE(o.acted) << "the Goal stage never started: " << slurp(log);
  EXPECT_EQ(o.code, 130) << slurp(log);
  const std::string out = slurp(log);
  EXPECT_NE(
      out.find("cbtrl launch: interrupted; every process stopped; the checkpoints hold the partial policy of stage 1 (Goal)"),
      std::string::npos)
      << out;
  const auto at = readJson(dir / "interrupted.json");
  EXPECT_EQ(at["stage"].get<int>(), 1);
  EXPECT_EQ(at["stage_name"].get<std::string>(), "Goal");
  EXPECT_LT(at["controller_steps"].get<long>(), 10000000);
  EXPECT_EQ(at["stage_steps"].get<long>(), 10000000);
  const auto left = shmPortSegments(domain);
  EXPECT_TRUE(left.empty()) << "shared-memory segments left behind, e.g. /dev/shm/" << (left.empty() ? "" : left.front());
  // Its partial policies evaluate, with a warning, and the evaluation says so.
  const fs::path eval_log = dir.string() + ".eval.log";
  EXPECT_EQ(run(std::string(CBTRL_CLI) + " eval " + dir.string() + " --episodes 4", eval_log), 0) << slurp(eval_log);
  EXPECT_NE(slurp(eval_log).find("was interrupted in stage 1 (Goal) at "), std::string::npos) << slurp(eval_log);
  EXPECT_EQ(readJson(dir / "eval.json")["interrupted"]["stage"].get<int>(), 1);
  fs::remove_all(dir);
  fs::remove(log);
  fs::remove(eval_log);
  fs::remove(pid_file);
}

TEST(Launch, AnActorThatDiesComesBackUnderANewIdAndTheRunFinishesWithEveryDeliveredBatchOnce) {
  const fs::path dir = freshDir("actor-restart");
  const int domain = testDomain(9);
  const std::string cmd = std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short.yaml --actors 2 --domain " + std::to_string(domain) + " --actor-restarts 1" +
                          kLittleLearning + " --out " + dir.string();
  const fs::path log = dir.string() + ".log";
  nlohmann::json launch;
  const LaunchOutcome o = launchActingOnce(cmd, log, 100ms, 120s, killOnceMetricsHave(dir, 3, "actor-1", launch));
  ASSERT_TRUE(o.acted) << "the run never started: " << slurp(log);
  ASSERT_EQ(o.code, 0) << slurp(log);
  EXPECT_NE(slurp(log).find("cbtrl launch: actor-1 comes back as actor-1.r1"), std::string::npos) << slurp(log);
  const auto replacement = readJson(dir / "actors" / "actor-1.r1.json");
  const long replacement_published = replacement["batches_published"].get<long>();
  EXPECT_GT(replacement_published, 0);
  const auto trainer = readJson(dir / "delivery" / "feasibility.json");
  for (const char* consumer : {"learner", "feasibility"}) {
    const auto d = readJson(dir / "delivery" / (std::string(consumer) + ".json"));
    EXPECT_TRUE(d["complete"].get<bool>()) << consumer << ": " << d.dump();
    EXPECT_EQ(d["duplicates"].get<long>(), 0) << consumer;
    EXPECT_EQ(d["superseded"]["actor-1"]["by"].get<std::string>(), "actor-1.r1") << consumer << ": " << d.dump();
    EXPECT_EQ(d["actors"]["actor-1.r1"]["received"].get<long>(), replacement_published) << consumer;
  }
  // The trainer's log holds each batch it received once: the dead actor's, the replacement's and actor-0's.
  long received = 0;
  for (const auto& [id, a] : trainer["actors"].items()) received += a["received"].get<long>();
  EXPECT_EQ(trainer["log_records"].get<long>(), received);
  EXPECT_TRUE(fs::exists(dir / "eval.json"));
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(Launch, ALearnerKilledInAStageIsRestartedFromTheLastFinishedStageAndTheRunFinishesWithEveryBatchLoggedOnce) {
  // --learner-restarts 1: a learner that dies comes back as the run's incarnation
  // 1. It goes on from the last finished stage (progress.json, the checkpoints),
  // trains the stage it died in again from its start with versions from 10^9, and
  // the actors begin that stage again with it.
  const fs::path dir = freshDir("learner-restart");
  const int domain = testDomain(10);
  const std::string cmd = std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short.yaml --actors 2 --domain " + std::to_string(domain) + " --learner-restarts 1" +
                          kLittleLearning + " --set stages[1].steps=32000 --out " + dir.string();
  const fs::path log = dir.string() + ".log";
  // Kill it as soon as it has finished stage 0 (a stage-1 row may be there or not):
  // the whole of stage 1 is the margin before it would publish the run's stop.
  pid_t killed = -1;
  long stage0_rows = 0;
  const LaunchOutcome o = launchActingOnce(cmd, log, 10ms, 120s, [&] {
    if (!fs::exists(dir / "progress.json")) return false;
    std::ifstream metrics(dir / "metrics.csv");
    for (std::string line; std::getline(metrics, line);) stage0_rows += line.starts_with("0,");
    killed = launchedPid(dir, "learner");
    ::kill(killed, SIGKILL);
    return true;
  });
  ASSERT_TRUE(o.acted) << "the learner never reached stage 1: " << slurp(log);
  ASSERT_EQ(o.code, 0) << slurp(log);
  EXPECT_NE(slurp(log).find("learner (pid " + std::to_string(killed) + ") died: killed by signal 9 (SIGKILL); restarting it"),
            std::string::npos)
      << slurp(log);
  const std::string learner_log = slurp(dir / "logs" / "learner.log");
  EXPECT_NE(
      learner_log.find("learner: restart 1 of this run: going on from stage 1 with the checkpoints of the stages before it"),
      std::string::npos)
      << learner_log;
  for (const std::string actor : {"actor-0", "actor-1"}) {
    const std::string actor_log = slurp(dir / "logs" / (actor + ".log"));
    EXPECT_NE(actor_log.find(actor + ": the learner restarted (incarnation 1): stage 1 begins again"), std::string::npos)
        << actor_log;
  }

  // Every batch is in the trainer's log once; the restarted learner got every
  // batch from its joining on, and the actors acted with its versions.
  const auto trainer = readJson(dir / "delivery" / "feasibility.json");
  const auto learner = readJson(dir / "delivery" / "learner.json");
  std::map<std::string, nlohmann::json> actors;
  for (const std::string actor : {"actor-0", "actor-1"}) actors[actor] = readJson(dir / "actors" / (actor + ".json"));
  cbtrl::testing::expectEveryBatchLoggedOnce(trainer, actors);
  EXPECT_TRUE(learner["complete"].get<bool>()) << learner.dump();
  EXPECT_EQ(learner["duplicates"].get<long>(), 0);
  for (const auto& [actor, own] : actors) {
    EXPECT_TRUE(learner["actors"][actor].contains("joined_at")) << learner.dump();
    EXPECT_GE(learner["actors"][actor]["max_policy_version_used"].get<std::uint64_t>(), 1'000'000'000u) << actor;
  }

  // The run's files: stage 0's rows as they were, stage 1's from the restarted
  // learner alone (its steps and the wall time never go back), both stages summarised.
  std::ifstream metrics(dir / "metrics.csv");
  std::string line;
  std::getline(metrics, line);
  long rows0 = 0, last_steps = -1;
  double last_wall = -1;
  std::vector<std::tuple<std::string, long, double>> csv_violations;  // stage, env steps, violations
  for (; std::getline(metrics, line);) {
    const auto fields = cbtrl::training::splitCsvLine(line);
    ASSERT_EQ(fields.size(), 23u) << line;
    csv_violations.emplace_back(fields[1], std::stol(fields[2]), std::stod(fields[8]));
    const double wall = std::stod(fields[4]);
    EXPECT_GE(wall, last_wall) << line;
    last_wall = wall;
    if (fields[0] == "0") ++rows0;
    if (fields[0] != "1") continue;
    const long steps = std::stol(fields[3]);
    EXPECT_GE(steps, last_steps) << "a row of the dead learner's stage 1 is left: " << line;
    last_steps = steps;
    EXPECT_GE(std::stoull(fields[10]), 1'000'000'000u) << line;
  }
  EXPECT_EQ(rows0, stage0_rows);
  // TensorBoard likewise: one event file, whose violation points are metrics.csv's
  // rows, none of the dead learner's stage 1 drawn over the new one's.
  std::vector<fs::path> event_files;
  for (const auto& e : fs::directory_iterator(dir / "tensorboard")) event_files.push_back(e.path());
  ASSERT_EQ(event_files.size(), 1u);
  std::vector<std::tuple<std::string, long, double>> tb_violations;
  for (const auto& e : cbtrl::test::readEvents(event_files.front())) {
    if (e.tag.starts_with("violations/")) tb_violations.emplace_back(e.tag.substr(11), e.step, e.value);
  }
  EXPECT_EQ(tb_violations, csv_violations);
  const auto summary = readJson(dir / "train_summary.json");
  EXPECT_GE(summary["controllers"]["Safety"]["controller_steps"].get<long>(), 16000);
  EXPECT_GE(summary["controllers"]["Goal"]["controller_steps"].get<long>(), 32000);
  EXPECT_EQ(readJson(dir / "progress.json")["stages_done"].get<long>(), 2);
  EXPECT_TRUE(fs::exists(dir / "eval.json"));
  EXPECT_TRUE(shmPortSegments(domain).empty());
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(Launch, AResumedRunKeepsTheViolationsOfTheStagesItsFirstLaunchFinished) {
  // A resumed launch's actors are new and report no violations of the stages the
  // first launch finished: those stages keep what the first launch's actors last
  // reported (its learner writes that into progress.json when it is stopped),
  // which is every row of violations.csv of those stages. BTRL, Goal under the tree
  // first, so that the finished stage has violations to lose.
  const fs::path dir = freshDir("resume-violations");
  const int domain = testDomain(13);
  const fs::path pid_file = dir.string() + ".pid";
  const std::string cmd = "sh -c 'echo $$ > " + pid_file.string() + "; exec " + CBTRL_CLI + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short.yaml --actors 2 --domain " + std::to_string(domain) + kLittleLearning +
                          " --set method=btrl --set \"stages=[{controller: Goal, setup: task, under_tree: true, steps: 16000},"
                          " {controller: Safety, setup: Safety, under_tree: false, steps: 64000}]\" --out " +
                          dir.string() + "'";
  const fs::path log = dir.string() + ".log";
  auto stage1Rows = [&] {
    std::ifstream metrics(dir / "metrics.csv");
    long rows = 0;
    for (std::string line; std::getline(metrics, line);) rows += line.starts_with("1,");
    return rows;
  };
  // A few rows into stage 1: the actors' statistics since they left stage 0 have arrived.
  const LaunchOutcome o = launchActingOnce(cmd, log, 10ms, 120s, interruptWhen(pid_file, [&] { return stage1Rows() >= 8; }));
  ASSERT_TRUE(o.acted) << "stage 1 never began: " << slurp(log);
  ASSERT_EQ(o.code, 130) << slurp(log);
  ASSERT_EQ(
      run(std::string(CBTRL_CLI) + " launch --resume " + dir.string() + " --actors 2 --domain " + std::to_string(domain), log), 0)
      << slurp(log);

  long stage0_rows = 0;
  {
    std::ifstream violations(dir / "violations.csv");
    std::string line;
    std::getline(violations, line);
    for (; std::getline(violations, line);) stage0_rows += cbtrl::training::splitCsvLine(line).at(1) == "0";
  }
  const auto summary = readJson(dir / "train_summary.json");
  EXPECT_GT(stage0_rows, 0) << "BTRL's Goal under the tree leaves C_Goal";
  EXPECT_EQ(summary["controllers"]["Goal"]["violations"].get<long>(), stage0_rows) << summary.dump();
  fs::remove_all(dir);
  fs::remove(log);
  fs::remove(pid_file);
}

TEST(Launch, ARunWhoseLearnerDiedInTheFinalEvaluationIsFinishedByResume) {
  // Killed after every stage and every actor finished, the learner is not
  // restarted (it had published the run's stop) and the launch fails. The resumed
  // launch has nothing to train: its learner stops the new actors at once, and
  // must still hear each one's final report (an actor that left before the
  // consumers' readers matched took it with it: 1 of 23 such resumes failed so
  // before the actors waited for the acknowledgment this test checks).
  const fs::path dir = freshDir("resume-final-eval");
  const int domain = testDomain(14);
  const std::string cmd = std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short.yaml --actors 2 --domain " + std::to_string(domain) + kLittleLearning +
                          " --set evaluation.final_episodes=10000 --out " + dir.string();
  const fs::path log = dir.string() + ".log";
  const LaunchOutcome o = launchActingOnce(cmd, log, 10ms, 120s, [&] {
    // The learner writes its delivery report once every actor finished, then evaluates.
    if (!fs::exists(dir / "delivery" / "learner.json")) return false;
    ::kill(launchedPid(dir, "learner"), SIGKILL);
    return true;
  });
  ASSERT_TRUE(o.acted) << "the actors never finished: " << slurp(log);
  ASSERT_EQ(o.code, 1) << "the learner finished before it was killed: " << slurp(log);
  ASSERT_EQ(readJson(dir / "progress.json")["stages_done"].get<long>(), 2);

  ASSERT_EQ(
      run(std::string(CBTRL_CLI) + " launch --resume " + dir.string() + " --actors 2 --domain " + std::to_string(domain), log), 0)
      << slurp(log) << slurp(dir / "logs" / "learner.log");
  const std::string learner_log = slurp(dir / "logs" / "learner.log");
  EXPECT_NE(learner_log.find("learner: restart 1 of this run: going on from stage 2"), std::string::npos) << learner_log;
  for (const std::string actor : {"actor-0.resume1", "actor-1.resume1"}) {
    const auto report = readJson(dir / "actors" / (actor + ".json"));
    EXPECT_EQ(report["batches_published"].get<long>(), 0) << actor;
    EXPECT_TRUE(report["final_statistics_acknowledged"].get<bool>()) << actor;
  }
  EXPECT_TRUE(readJson(dir / "delivery" / "learner.json")["complete"].get<bool>());
  EXPECT_EQ(readJson(dir / "eval.json")["episodes"].get<long>(), 10000);
  const auto summary = readJson(dir / "train_summary.json");
  EXPECT_GE(summary["controllers"]["Goal"]["controller_steps"].get<long>(), 16000);
  EXPECT_TRUE(shmPortSegments(domain).empty());
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(Launch, ARunStoppedByCtrlCIsResumedAndFinishesWithEveryBatchLoggedOnceAndAFinishedRunIsNotResumed) {
  // cbtrl launch --resume RUN: the run's own config, its learner as incarnation 1
  // from the last finished stage, its trainer from its log, actors under new ids.
  const fs::path dir = freshDir("resume");
  const int domain = testDomain(11);
  const fs::path pid_file = dir.string() + ".pid";
  const std::string cmd = "sh -c 'echo $$ > " + pid_file.string() + "; exec " + CBTRL_CLI + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short.yaml --actors 2 --domain " + std::to_string(domain) + kLittleLearning +
                          " --set stages[1].steps=32000 --out " + dir.string() + "'";
  const fs::path log = dir.string() + ".log";
  // Interrupted once stage 0 is done, with stage 1 far from it.
  const LaunchOutcome o =
      launchActingOnce(cmd, log, 10ms, 120s, interruptWhen(pid_file, [&] { return fs::exists(dir / "progress.json"); }));
  ASSERT_TRUE(o.acted) << "stage 0 never finished: " << slurp(log);
  ASSERT_EQ(o.code, 130) << slurp(log);
  ASSERT_TRUE(fs::exists(dir / "interrupted.json"));

  // A record the resumed trainer must not learn from: CRC-valid, in the log's own
  // identity, a NaN observation (as a build that did not check might have stored).
  // The restart skips and reports it, and goes on.
  const fs::path dataset = dir / "feasibility" / "transitions.log";
  {
    cbtrl::feasibility::DatasetIdentity identity;
    std::optional<cbtrl::feasibility::LoggedBatch> first;
    cbtrl::feasibility::readTransitionLog(
        dataset,
        [&](cbtrl::feasibility::LoggedBatch&& r) {
          if (!first) first = std::move(r);
        },
        nullptr, {}, &identity);
    ASSERT_TRUE(first.has_value()) << "stage 0 left no batch in the trainer's log";
    first->actor = "stored-by-an-old-build";
    first->batch.obs[1] = std::nanf("");
    cbtrl::feasibility::TransitionLog(dataset, nullptr, identity).append(*first);
  }

  const std::string resume =
      std::string(CBTRL_CLI) + " launch --resume " + dir.string() + " --actors 2 --domain " + std::to_string(domain);
  ASSERT_EQ(run(resume, log), 0) << slurp(log);
  EXPECT_NE(slurp(log).find("cbtrl launch: resuming " + dir.string() + " (launch 1 of this run)"), std::string::npos)
      << slurp(log);
  EXPECT_FALSE(fs::exists(dir / "interrupted.json")) << "the run is no longer interrupted";
  const std::string learner_log = slurp(dir / "logs" / "learner.log");
  EXPECT_NE(learner_log.find("learner: restart 1 of this run: going on from stage 1"), std::string::npos) << learner_log;
  const auto launch = readJson(dir / "launch.json");
  EXPECT_EQ(launch["launch"].get<int>(), 1);
  EXPECT_EQ(launch["learner_incarnation"].get<int>(), 1);
  EXPECT_TRUE(launch["processes"].contains("actor-0.resume1")) << launch.dump();

  // Every batch of both launches is in the trainer's log once; the new actors'
  // batches all reached the learner.
  std::map<std::string, nlohmann::json> first, resumed;
  for (const std::string actor : {"actor-0", "actor-1"}) first[actor] = readJson(dir / "actors" / (actor + ".json"));
  for (const std::string actor : {"actor-0.resume1", "actor-1.resume1"})
    resumed[actor] = readJson(dir / "actors" / (actor + ".json"));
  std::map<std::string, nlohmann::json> every = first;
  every.insert(resumed.begin(), resumed.end());
  const auto trainer = readJson(dir / "delivery" / "feasibility.json");
  const long published = cbtrl::testing::expectEveryBatchOnceAt(trainer, every);
  EXPECT_EQ(trainer["log_records"].get<long>(), published + 1) << "the actors' batches once, and the bad record kept as it was";
  EXPECT_EQ(trainer["rejected_batches"].get<long>(), 1) << trainer.dump();
  EXPECT_EQ(trainer["rejected"]["stored-by-an-old-build"]["rejected"].get<long>(), 1) << trainer.dump();
  const std::string trainer_log = slurp(dir / "logs" / "feasibility.log");
  EXPECT_NE(trainer_log.find("stored-by-an-old-build"), std::string::npos) << "the skipped record is named: " << trainer_log;
  cbtrl::testing::expectEveryBatchOnceAt(readJson(dir / "delivery" / "learner.json"), resumed);
  const auto summary = readJson(dir / "train_summary.json");
  EXPECT_GE(summary["controllers"]["Safety"]["controller_steps"].get<long>(), 16000);
  EXPECT_GE(summary["controllers"]["Goal"]["controller_steps"].get<long>(), 32000);
  EXPECT_TRUE(fs::exists(dir / "eval.json"));
  EXPECT_TRUE(shmPortSegments(domain).empty());

  // A finished run is not resumed, and is left as it was.
  const std::string eval_before = slurp(dir / "eval.json");
  EXPECT_EQ(run(resume, log), 1);
  EXPECT_NE(slurp(log).find(dir.string() + " holds a finished run (train_summary.json): nothing to resume"), std::string::npos)
      << slurp(log);
  EXPECT_EQ(slurp(dir / "eval.json"), eval_before);
  fs::remove_all(dir);
  fs::remove(log);
  fs::remove(pid_file);
}

TEST(Launch, ALearnerThatHearsFromNoActorEndsWithAStallErrorInsteadOfWaitingForEver) {
  // An actor that never comes (a wrong domain, a crashed pod) must not hang the run.
  const fs::path dir = freshDir("stall");
  const std::string learner = (fs::path(CBTRL_CLI).parent_path() / "cbtrl-learner").string();
  const std::string cmd = learner + " --config " + CBTRL_SOURCE_DIR + "/tests/data/cbtrl_short.yaml --run-dir " + dir.string() +
                          " --domain " + std::to_string(testDomain(3)) + " --actors 1 --stall-timeout 2";
  const fs::path log = dir.string() + ".log";
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(run(cmd, log), 1) << slurp(log);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 60s);
  const std::string out = slurp(log);
  EXPECT_NE(out.find("cbtrl-learner learner: error: stage 0 (Safety) received no transitions for 2 s at 0 of 16000 steps; "
                     "the actors last reported: no actor has reported"),
            std::string::npos)
      << out;
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(Launch, AnActorAndATrainerThatMissAPeerJoinAgainAsNewParticipantsAndTheRunFinishes) {
  // The learner starts 5 s after the feasibility trainer and the actor, which
  // rejoin every 2 s meanwhile (the actor misses a reader of its transitions, the
  // trainer the run control): the participants made anew must find the learner's
  // control and weights and deliver every batch exactly once (the recovery from
  // Fast DDS 2.9's secured pairs that never match, docs/security.md).
  const fs::path dir = freshDir("rejoin");
  fs::create_directories(dir);
  const std::string bin = fs::path(CBTRL_CLI).parent_path().string();
  const std::string common =
      " --config " + std::string(CBTRL_SOURCE_DIR) + "/tests/data/cbtrl_short.yaml --run-dir " + dir.string() +
      " --run-id rejoin --domain " + std::to_string(testDomain(7)) +
      " --actors 1 --set stages[0].steps=4096 --set stages[1].steps=4096 --set feasibility.pretrain_updates=50"
      " --set feasibility.updates_per_collect=5 --set evaluation.final_episodes=5";
  auto role = [&](const std::string& name, const std::string& args) {
    return std::async(std::launch::async, [=] { return run(bin + "/" + name + common + args, dir / (name + ".log")); });
  };
  auto trainer = role("cbtrl-feasibility", " --rejoin-after 2");
  auto actor = role("cbtrl-actor", " --id actor-0 --rejoin-after 2");
  std::this_thread::sleep_for(5s);
  auto learner = role("cbtrl-learner", " --stall-timeout 60");
  for (auto* f : {&learner, &actor, &trainer}) ASSERT_EQ(f->wait_for(240s), std::future_status::ready);
  EXPECT_EQ(learner.get(), 0) << slurp(dir / "cbtrl-learner.log");
  EXPECT_EQ(trainer.get(), 0) << slurp(dir / "cbtrl-feasibility.log");
  EXPECT_EQ(actor.get(), 0) << slurp(dir / "cbtrl-actor.log");
  const std::string actor_log = slurp(dir / "cbtrl-actor.log");
  EXPECT_NE(actor_log.find(" of 2 readers of its transitions for 2 s; joining again as a new participant"), std::string::npos)
      << actor_log;
  const std::string trainer_log = slurp(dir / "cbtrl-feasibility.log");
  EXPECT_NE(trainer_log.find("feasibility: no run control for 2 s; joining again as a new participant"), std::string::npos)
      << trainer_log;
  const auto report = readJson(dir / "actors" / "actor-0.json");
  EXPECT_GE(report["rejoins"].get<long>(), 1);
  EXPECT_GT(report["batches_published"].get<long>(), 0);
  cbtrl::testing::expectEveryBatchOnce(readJson(dir / "delivery" / "learner.json"),
                                       readJson(dir / "delivery" / "feasibility.json"), {{"actor-0", report}});
  EXPECT_TRUE(fs::exists(dir / "eval.json"));
  fs::remove_all(dir);
}

TEST(Launch, AFeasibilityTrainerKilledInAStageIsRestartedAndGoesOnWithoutLosingATransition) {
  // --feasibility-restarts 1: the launcher starts a trainer that died again. The
  // new one reads its log back, goes on from its checkpointed estimator under new
  // version numbers, and gets the batches it missed from the actors' transient-local
  // history; duplicates of what it had logged are refused.
  const fs::path dir = freshDir("restart");
  const int domain = testDomain(4);
  const std::string cmd = std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short.yaml --actors 2 --feasibility-restarts 1 --domain " + std::to_string(domain) +
                          " --out " + dir.string();
  const fs::path log = dir.string() + ".log";
  // Kill it once it has checkpointed its estimator for the Goal stage (stage 1).
  // The stage cannot end while no trainer runs: CBTRL actors stop two batches
  // after the newest estimator.
  pid_t killed = -1;
  long version_at_kill = -1;
  const LaunchOutcome o = launchActingOnce(cmd, log, 100ms, 120s, [&] {
    try {
      const auto state = readJson(dir / "feasibility" / "state.json");
      if (state["checkpoint_stage"].get<long>() != 1) return false;
      version_at_kill = state["versions"]["2"].get<long>();
      killed = launchedPid(dir, "feasibility");
    } catch (const std::exception&) {
      return false;  // not written yet
    }
    ::kill(killed, SIGKILL);
    return true;
  });
  ASSERT_TRUE(o.acted) << "the Goal stage's estimator was never checkpointed: " << slurp(log);
  ASSERT_EQ(o.code, 0) << slurp(log);
  const std::string out = slurp(log);
  EXPECT_NE(out.find("feasibility (pid " + std::to_string(killed) + ") died: killed by signal 9 (SIGKILL); restarting it"),
            std::string::npos)
      << out;
  const std::string trainer_log = slurp(dir / "logs" / "feasibility.log");
  EXPECT_NE(trainer_log.find("batches read back from"), std::string::npos) << trainer_log;
  EXPECT_NE(trainer_log.find("restarted in stage 1: Q for node 2 from its checkpoint"), std::string::npos) << trainer_log;
  // Its predecessor was killed, perhaps inside a write to a peer's shared-memory
  // port: the new one joins over UDP, hears the learner, and publishes again.
  const std::size_t rejoined = trainer_log.find("waiting for the learner's run control", trainer_log.find("restarted after"));
  EXPECT_NE(rejoined, std::string::npos) << trainer_log;
  EXPECT_NE(trainer_log.find("(UDP only)", trainer_log.find("restarted after")), std::string::npos) << trainer_log;
  EXPECT_NE(trainer_log.find("run control received (stage 1)", rejoined), std::string::npos) << trainer_log;
  EXPECT_NE(trainer_log.find("stage 1: Q for node 2 published again as version", rejoined), std::string::npos) << trainer_log;
  EXPECT_EQ(trainer_log.find("stage 1: Q for node 2 pretrained", trainer_log.find("restarted in stage 1")), std::string::npos)
      << "the restarted trainer went on from its checkpoint, without pretraining again: " << trainer_log;

  // Nothing lost: every batch of every actor is in the trainer's log once, and the
  // learner, never interrupted, saw each exactly once.
  const auto trainer = readJson(dir / "delivery/feasibility.json");
  const auto learner = readJson(dir / "delivery/learner.json");
  EXPECT_TRUE(trainer["complete"].get<bool>()) << trainer.dump();
  EXPECT_TRUE(learner["complete"].get<bool>()) << learner.dump();
  EXPECT_EQ(learner["duplicates"].get<long>(), 0);
  long published = 0;
  for (const std::string actor : {"actor-0", "actor-1"}) {
    const auto a = readJson(dir / "actors" / (actor + ".json"));
    published += a["batches_published"].get<long>();
    EXPECT_EQ(trainer["actors"][actor]["contiguous"].get<long>(), a["batches_published"].get<long>()) << actor;
  }
  EXPECT_EQ(trainer["log_records"].get<long>(), published) << "every batch is in the on-disk dataset once";
  // The actors heard the restarted trainer: its versions went on above its predecessor's.
  const auto summary = readJson(dir / "train_summary.json");
  EXPECT_GE(summary["controllers"]["Goal"]["controller_steps"].get<long>(), 16000);
  const long last_version = readJson(dir / "feasibility" / "state.json")["versions"]["2"].get<long>();
  EXPECT_GT(last_version, version_at_kill);
  for (const std::string actor : {"actor-0", "actor-1"}) {
    const long used = learner["actors"][actor]["max_estimator_version_used"].get<long>();
    EXPECT_GT(used, version_at_kill) << actor << " acted with an estimator of the restarted trainer";
    EXPECT_LE(used, last_version) << actor;
  }
  EXPECT_TRUE(shmPortSegments(domain).empty());
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(Launch, RandomRolesKilledThreeTimesInOneRunAreRestartedAndTheRunFinishesWithEveryBatchLoggedOnce) {
  // The suite's short form of scripts/chaos-launch.sh: --restarts 3, and three
  // SIGKILLs, one of each role, in an order (and of an actor) a seeded generator
  // draws. Each comes once every process is up again after the last and the run
  // has gone on (4-43 new rows of metrics.csv), and while stage 1 is still to
  // finish: a process that dies after the run's stop is not restarted
  // (docs/distributed.md).
  const fs::path dir = freshDir("chaos");
  const int domain = testDomain(12);
  const std::string cmd = std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short.yaml --actors 2 --domain " + std::to_string(domain) + " --restarts 3" +
                          kLittleLearning + " --set stages[1].steps=160000 --out " + dir.string();
  const fs::path log = dir.string() + ".log";
  int code = -1;
  std::thread launcher([&] { code = run(cmd, log); });
  std::mt19937 draw(20261222);
  std::vector<std::string> roles = {"actor", "feasibility", "learner"};  // each once, in a drawn order
  std::shuffle(roles.begin(), roles.end(), draw);
  std::vector<std::pair<std::string, pid_t>> kills;
  auto killedBefore = [&](pid_t pid) {
    return std::any_of(kills.begin(), kills.end(), [pid](const auto& k) { return k.second == pid; });
  };
  long rows_when_up = -1;  // metrics.csv's rows once every process was up again
  long gap = 4;            // new rows to wait for after that
  for (const auto deadline = std::chrono::steady_clock::now() + 240s;
       kills.size() < 3 && std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(50ms);
    std::map<std::string, pid_t> processes;
    long stages_done = 0;
    try {
      const nlohmann::json launch = readJson(dir / "launch.json");
      for (const auto& [name, p] : launch["processes"].items()) processes[name] = p["pid"].get<pid_t>();
      if (fs::exists(dir / "progress.json")) stages_done = readJson(dir / "progress.json")["stages_done"].get<long>();
    } catch (const std::exception&) {
      continue;  // being written
    }
    if (stages_done >= 2) break;  // the run is at its end: too late for a restart
    bool all_up = processes.size() == 4;
    for (const auto& [name, pid] : processes) all_up = all_up && !killedBefore(pid) && ::kill(pid, 0) == 0;
    if (!all_up) {
      rows_when_up = -1;
      continue;
    }
    if (rows_when_up < 0) rows_when_up = metricsRows(dir);
    if (metricsRows(dir) < rows_when_up + gap) continue;
    std::vector<std::pair<std::string, pid_t>> of_role;
    for (const auto& [name, pid] : processes) {
      if (name.starts_with(roles[kills.size()])) of_role.emplace_back(name, pid);
    }
    const auto [victim, pid] = of_role.at(draw() % of_role.size());
    ::kill(pid, SIGKILL);
    kills.emplace_back(victim, pid);
    rows_when_up = -1;
    gap = 4 + static_cast<long>(draw() % 40);
  }
  launcher.join();
  std::string killed;
  for (const auto& [name, pid] : kills) killed += " " + name;
  std::cout << "killed" << killed << std::endl;
  ASSERT_EQ(kills.size(), 3u) << "killed only" << killed << " before stage 1 ended: " << slurp(log);
  ASSERT_EQ(code, 0) << "killed" << killed << ": " << slurp(log);
  const std::string out = slurp(log);
  for (const auto& [name, pid] : kills) {
    EXPECT_NE(out.find(name + " (pid " + std::to_string(pid) + ") died: killed by signal 9 (SIGKILL); restarting it"),
              std::string::npos)
        << out;
  }

  // Every batch in the trainer's log once: each actor that lived to the end had
  // all it published logged, in order; a killed one (no report of its own) was
  // superseded by its successor.
  const auto trainer = readJson(dir / "delivery" / "feasibility.json");
  EXPECT_TRUE(trainer["complete"].get<bool>()) << "killed" << killed << ": " << trainer.dump();
  long received = 0;
  for (const auto& [actor, got] : trainer["actors"].items()) {
    received += got["received"].get<long>();
    if (!fs::exists(dir / "actors" / (actor + ".json"))) {
      EXPECT_TRUE(trainer["superseded"].contains(actor)) << actor << " has no report and was not superseded: " << trainer.dump();
      continue;
    }
    EXPECT_EQ(got["contiguous"].get<long>(), readJson(dir / "actors" / (actor + ".json"))["batches_published"].get<long>())
        << actor;
  }
  EXPECT_EQ(trainer["log_records"].get<long>(), received) << "every batch is in the on-disk dataset once";
  EXPECT_TRUE(readJson(dir / "delivery" / "learner.json")["complete"].get<bool>());
  // The run ended as a run does: both stages done, the final evaluation written.
  EXPECT_EQ(readJson(dir / "progress.json")["stages_done"].get<long>(), 2);
  const auto summary = readJson(dir / "train_summary.json");
  EXPECT_GE(summary["controllers"]["Goal"]["controller_steps"].get<long>(), 160000);
  EXPECT_EQ(summary["final_eval"]["episodes"].get<long>(), 5);
  EXPECT_TRUE(shmPortSegments(domain).empty());
  fs::remove_all(dir);
  fs::remove(log);
}

namespace {
// The first reason a report gives for dropping `kind` messages from `sender`; "" if none were.
std::string firstReason(const nlohmann::json& report, const std::string& kind, const std::string& sender) {
  const nlohmann::json* j = &report;
  for (const std::string key : {"rejected_messages", kind.c_str(), "senders", sender.c_str(), "first_reason"}) {
    if (!j->is_object() || !j->contains(key)) return "";
    j = &(*j)[key];
  }
  return j->is_string() ? j->get<std::string>() : "";
}
}  // namespace

TEST(Launch, BadMessagesFromTheNetworkAreDroppedAndCountedAndTheRunGoesOn) {
  // A participant that knows the run's partition sends batches that do not fit it:
  // one with a NaN observation under a name of its own, one with an action out of
  // range under a real actor's name. Each consumer drops both before its ledger and
  // its log; the run finishes and the real actors' batches arrive exactly once.
  // It also sends an estimator with a NaN parameter (and a huge version), a run
  // control of a stage the run does not have, and statistics of an invented actor
  // with more successes than episodes: each receiver drops and counts them.
  const fs::path dir = freshDir("rogue");
  const int domain = testDomain(5);
  bool sent = false;
  int code = -1;
  const fs::path log = dir.string() + ".log";
  const std::string cmd = std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short.yaml --actors 2 --domain " + std::to_string(domain) +
                          " --set feasibility.pretrain_updates=50 --set feasibility.updates_per_collect=5"
                          " --set stages[0].steps=32000 --out " +
                          dir.string();
  // Cheap estimator training (the gates, not learning, are under test), and a first
  // stage long enough for the stranger to be found and heard before the run ends.
  std::thread launcher([&] { code = run(cmd, log); });
  // The rogue joins as the run's processes start (the run id, and so the
  // partition, is the run directory's absolute path): each finds it in its first
  // announcements. Joining once they were up, it was found only at the next
  // announcement of each side (every 0.5 s here), and under the suite's parallel
  // load an actor once ended its run before it had matched the stranger.
  cbtrl::transport::TransportOptions t;
  t.domain_id = domain;
  t.name = "rogue";
  t.partition = cbtrl::distributed::runPartition(dir.lexically_normal().string());
  {
    cbtrl::transport::Participant participant(t);
    cbtrl::transport::TransitionPublisher rogue(participant, "rogue"), impostor(participant, "actor-0");
    cbtrl::transport::WeightsPublisher weights(participant);
    cbtrl::transport::ControlPublisher control(participant);
    cbtrl::transport::StatsPublisher stats(participant);
    const auto shapes = cbtrl::training::makeRunContext(
        cbtrl::training::loadTrainConfig(std::string(CBTRL_SOURCE_DIR) + "/tests/data/cbtrl_short.yaml"));
    cbtrl::nn::ParameterSnapshot poisoned = shapes->feasibility->snapshot(2);
    poisoned.values[0] = std::nanf("");
    poisoned.version = 1'000'000'000;
    weights.publish("estimator/node2", poisoned, 1);
    cbtrl::transport::RunControl bogus;
    bogus.run = dir.lexically_normal().string();
    bogus.stage = 7;
    bogus.learning_controller = "Goal";
    cbtrl::transport::ProcessStats forged;
    forged.process = "actor-9";
    forged.run = bogus.run;
    forged.episodes = 1;
    forged.successes = 5;
    // Control and statistics every 100 ms while the run goes on, as a persistent stranger would.
    std::atomic<bool> run_over = false;
    std::thread persistent([&] {
      while (!run_over) {
        control.publish(bogus);
        stats.publish(forged);
        std::this_thread::sleep_for(100ms);
      }
    });
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    while (std::chrono::steady_clock::now() < deadline && (rogue.matchedReaders() < 2 || impostor.matchedReaders() < 2)) {
      std::this_thread::sleep_for(20ms);
    }
    cbtrl::rl::TransitionBatch b;
    b.observations = 4;
    b.mask_words = 1;
    b.env = {0};
    b.episode = {0};
    b.node = {2};
    b.obs = {0, 0, std::nanf(""), 0};
    b.next_obs = {0, 0, 0, 0};
    b.action = {3};
    b.reward = {0};
    b.flags = {0};
    b.mask = b.next_mask = {(1u << 25) - 1};
    b.log_prob = {-1};
    b.value = {0};
    b.conditions = b.next_conditions = {1};
    b.policy_version = b.estimator_version = {1};
    rogue.publish(b, 1);
    b.obs[2] = 0;
    b.action = {4000};
    impostor.publish(b, 1);
    sent = rogue.waitForAcknowledgments(10s) && impostor.waitForAcknowledgments(10s);
    launcher.join();
    run_over = true;
    persistent.join();
  }
  ASSERT_TRUE(sent) << "the rogue never matched the run's readers: " << slurp(log);
  ASSERT_EQ(code, 0) << slurp(log);
  for (const char* consumer : {"learner", "feasibility"}) {
    const auto report = readJson(dir / "delivery" / (std::string(consumer) + ".json"));
    EXPECT_TRUE(report["complete"].get<bool>()) << report.dump();
    EXPECT_EQ(report["rejected_batches"].get<long>(), 2) << report.dump();
    EXPECT_EQ(report["rejected"]["rogue"]["rejected"].get<long>(), 1) << report.dump();
    EXPECT_NE(report["rejected"]["actor-0"]["first_reason"].get<std::string>().find("action 4000 out of range"),
              std::string::npos);
    EXPECT_FALSE(report["actors"].contains("rogue")) << "a dropped batch never reaches the ledger";
    const auto a0 = readJson(dir / "actors" / "actor-0.json");
    EXPECT_EQ(report["actors"]["actor-0"]["contiguous"].get<long>(), a0["batches_published"].get<long>());
    EXPECT_EQ(report["actors"]["actor-0"]["duplicates"].get<long>(), 0) << "the impostor took no real batch's place";
    EXPECT_NE(slurp(dir / "logs" / (std::string(consumer) + ".log")).find("dropped batch 0 from 'rogue'"), std::string::npos);
    EXPECT_EQ(firstReason(report, "statistics", "actor-9"), "5 successes in 1 episodes") << report.dump();
    EXPECT_FALSE(report["actors"].contains("actor-9")) << "the invented actor is not waited for";
  }
  const auto learner = readJson(dir / "delivery" / "learner.json");
  EXPECT_EQ(firstReason(learner, "weights", "estimator/node2"), "a parameter that is not finite") << learner.dump();
  const auto trainer = readJson(dir / "delivery" / "feasibility.json");
  EXPECT_EQ(firstReason(trainer, "control", "run control"), "stage 7 of a run with 2") << trainer.dump();
  for (const std::string actor : {"actor-0", "actor-1"}) {
    const auto a = readJson(dir / "actors" / (actor + ".json"));
    EXPECT_EQ(firstReason(a, "weights", "estimator/node2"), "a parameter that is not finite") << a.dump();
    EXPECT_EQ(firstReason(a, "control", "run control"), "stage 7 of a run with 2") << a.dump();
  }
  long records = 0;
  cbtrl::feasibility::readTransitionLog(dir / "feasibility" / "transitions.log", [&](cbtrl::feasibility::LoggedBatch&& r) {
    EXPECT_NE(r.actor, "rogue");
    EXPECT_TRUE(r.batch.problem(4, 25, 2).empty()) << "only batches that fit the run are stored";
    ++records;
  });
  EXPECT_GT(records, 10);
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(Launch, AUsedRunDirectoryIsRefusedAndLeftAsItWas) {
  // Another run's feasibility log would be read back as this run's restart.
  const fs::path dir = freshDir("used");
  fs::create_directories(dir / "feasibility");
  { std::ofstream(dir / "feasibility" / "transitions.log") << "another run's"; }
  const std::string cmd = std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short.yaml --actors 1 --domain " + std::to_string(testDomain(6)) + " --out " +
                          dir.string();
  const fs::path log = dir.string() + ".log";
  EXPECT_EQ(run(cmd, log), 1);
  const std::string out = slurp(log);
  EXPECT_NE(out.find(dir.string() + " already holds files (feasibility, ...): a launch needs a new run directory"),
            std::string::npos)
      << out;
  EXPECT_FALSE(fs::exists(dir / "logs")) << "nothing was started in it";
  EXPECT_EQ(slurp(dir / "feasibility" / "transitions.log"), "another run's");
  // Nor is it a run to resume: it holds no launch.
  EXPECT_EQ(run(std::string(CBTRL_CLI) + " launch --resume " + dir.string() + " --domain " + std::to_string(testDomain(6)), log),
            1);
  EXPECT_NE(slurp(log).find(dir.string() + " holds no launch (launch.json and config.yaml): nothing to resume"),
            std::string::npos)
      << slurp(log);
  EXPECT_FALSE(fs::exists(dir / "logs"));
  EXPECT_EQ(slurp(dir / "feasibility" / "transitions.log"), "another run's");
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(Launch, TheDefaultDomainComesFromTheRunDirectoryAndIsNeverZero) {
  std::set<int> seen;
  for (int i = 0; i < 200; ++i) {
    const fs::path dir = fs::path("/tmp/runs") / ("seed" + std::to_string(i));
    const int d = cbtrl::distributed::domainFor(dir);
    EXPECT_GE(d, 1);
    EXPECT_LE(d, 232);
    EXPECT_EQ(d, cbtrl::distributed::domainFor(dir)) << "the same directory, the same domain";
    seen.insert(d);
  }
  EXPECT_GT(seen.size(), 100u) << "runs rarely share a domain";
}
