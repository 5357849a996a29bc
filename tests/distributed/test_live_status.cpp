// RUN/live/processes.json (LiveStatus): each process's last statistics, its lag
// behind the newest networks, and the steps each node acted since the last write.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "cbtrl/distributed/live_status.h"

using cbtrl::distributed::LiveStatus;
using cbtrl::distributed::ProcessState;
using cbtrl::transport::ProcessStats;
namespace fs = std::filesystem;

namespace {
ProcessStats stats(const std::string& name, std::uint32_t stage, std::uint64_t policy, std::uint64_t estimator) {
  ProcessStats s;
  s.process = name;
  s.stage = stage;
  s.policy_version = policy;
  s.estimator_version = estimator;
  return s;
}
}  // namespace

TEST(LiveStatus, LagIsHowFarAnActorActsBehindTheNewestNetworksAndNodeStepsCountOverTheLastSecond) {
  const fs::path dir = fs::temp_directory_path() / ("cbtrl-live-status-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  LiveStatus live(dir, 2);
  std::map<std::string, ProcessStats> all;
  all["learner"] = stats("learner", 1, 10, 0);
  all["learner"].queue_depth = 3;
  all["feasibility"] = stats("feasibility", 1, 0, 7);
  all["actor-0"] = stats("actor-0", 1, 8, 7);
  all["actor-0"].node_steps = {0, 100, 50};
  all["actor-0"].active_nodes = {2, 1};
  all["actor-1"] = stats("actor-1", 0, 4, 2);  // still in the previous stage
  const std::vector<ProcessState> procs = {{"learner", 11, true},
                                           {"feasibility", 12, true},
                                           {"actor-0", 13, true},
                                           {"actor-1", 14, false, 137},
                                           {"actor-2", 15, true}};
  auto j = live.update(all, procs, 2.0);
  ASSERT_EQ(j["processes"].size(), 5u);
  EXPECT_EQ(j["processes"][0]["queue_depth"], 3);
  const auto& a0 = j["processes"][2];
  EXPECT_EQ(a0["policy_lag"], 2);
  EXPECT_EQ(a0["estimator_lag"], 0);
  EXPECT_EQ(a0["active_nodes"], nlohmann::ordered_json({2, 1}));
  EXPECT_EQ(a0["node_steps_interval"], nlohmann::ordered_json({0, 100, 50}));
  EXPECT_FALSE(j["processes"][3].contains("policy_lag")) << "another stage's policy: no lag to speak of";
  EXPECT_EQ(j["processes"][3]["estimator_lag"], 5);
  EXPECT_FALSE(j["processes"][3]["running"].get<bool>());
  EXPECT_EQ(j["processes"][3]["exit_code"], 137) << "killed by SIGKILL";
  EXPECT_FALSE(j["processes"][2].contains("exit_code")) << "still running";
  EXPECT_FALSE(j["processes"][4]["reported"].get<bool>()) << "started, not heard from yet";

  all["actor-0"].node_steps = {0, 130, 90};
  live.write(all, procs, 3.5);
  std::ifstream in(dir / "live" / "processes.json");
  const auto written = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(written["interval_seconds"].get<double>(), 1.5);
  EXPECT_EQ(written["processes"][2]["node_steps_interval"], nlohmann::json({0, 30, 40}));
  // A quarter of a second later the interval still starts at the call of 2 s (the newest at least a second old).
  all["actor-0"].node_steps = {0, 140, 95};
  j = live.update(all, procs, 3.75);
  EXPECT_DOUBLE_EQ(j["interval_seconds"].get<double>(), 1.75);
  EXPECT_EQ(j["processes"][2]["node_steps_interval"], nlohmann::ordered_json({0, 40, 45}));
  // A restarted actor counts from 0 again: its new counts are the interval's (since the call of 3.5 s).
  all["actor-0"].node_steps = {0, 5, 0};
  j = live.update(all, procs, 4.5);
  EXPECT_EQ(j["processes"][2]["node_steps_interval"], nlohmann::ordered_json({0, 5, 0}));
  fs::remove_all(dir);
}
