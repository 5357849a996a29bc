// `cbtrl analyze` run as a user runs it: the real binary, its stdout and exit code.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../support/run_command.h"

using cbtrl::testing::runCommand;
using nlohmann::json;

namespace {

const std::string kCli = CBTRL_CLI;
const std::string kTrees = std::string(CBTRL_SOURCE_DIR) + "/trees/";

json analyzeState(const std::string& tree, const std::string& state) {
  const auto r = runCommand(kCli + " analyze " + tree + " --state '" + state + "' --json");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return json::parse(r.out);
}

}  // namespace

TEST(CliAnalyze, GoalReachStatesAsJson) {
  const std::string tree = kTrees + "goal_reach_2d.xml";
  json j = analyzeState(tree, "Safe=0,AtGoal=0");
  EXPECT_EQ(j["active"], "Safety");
  EXPECT_EQ(j["active_index"], 1);
  EXPECT_EQ(j["root_status"], "RUNNING");
  EXPECT_EQ(j["progression"], json::array({"Safety", "Goal"}));
  EXPECT_EQ(j["in_convergence_set"], (json{{"Safety", true}, {"Goal", false}}));

  j = analyzeState(tree, "AtGoal=1, Safe=1");
  EXPECT_TRUE(j["active"].is_null());
  EXPECT_EQ(j["active_index"], 0);
  EXPECT_EQ(j["root_status"], "SUCCESS");
  EXPECT_EQ(j["in_convergence_set"]["Goal"], true);
}

TEST(CliAnalyze, WarehouseStatesAsJson) {
  const std::string tree = kTrees + "warehouse.xml";
  json j = analyzeState(tree, "Safe=1,ItemPlaced=0,HaveItem=1,AtGoal=0,NearItem=1");
  EXPECT_EQ(j["active"], "MoveToGoal");
  EXPECT_EQ(j["active_index"], 3);
  EXPECT_EQ(j["in_convergence_set"]["Grasp"], true);
  EXPECT_EQ(j["in_convergence_set"]["Place"], false);
  j = analyzeState(tree, "Safe=0,ItemPlaced=0,HaveItem=1,AtGoal=1,NearItem=1");
  EXPECT_EQ(j["root_status"], "FAILURE");
  EXPECT_TRUE(j["active"].is_null());
  EXPECT_EQ(j["in_convergence_set"]["MoveToItem"], false);
}

TEST(CliAnalyze, PrintsRegionsInProgressionOrder) {
  const auto r = runCommand(kCli + " analyze " + kTrees + "warehouse.xml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto at = [&](const std::string& s) { return r.out.find(s); };
  EXPECT_LT(at("1. MoveToItem  [controller Move]"), at("2. Grasp"));
  EXPECT_LT(at("2. Grasp"), at("3. MoveToGoal  [controller Move]"));
  EXPECT_LT(at("3. MoveToGoal"), at("4. Place"));
  EXPECT_NE(at("C_1:     Safe\n"), std::string::npos) << r.out;
  EXPECT_NE(at("Omega_4: Safe && !ItemPlaced && HaveItem && AtGoal"), std::string::npos) << r.out;

  const auto j = runCommand(kCli + " analyze " + kTrees + "goal_reach_2d.xml --json");
  ASSERT_EQ(j.exit_code, 0);
  const json analysis = json::parse(j.out);
  EXPECT_EQ(analysis["progression"][1]["operating_region"], "Safe && !AtGoal");
  EXPECT_EQ(analysis["progression"][1]["convergence_set"], "Safe");
  EXPECT_EQ(analysis["goal_region"], "Safe && AtGoal");
}

TEST(CliAnalyze, AnUnseenTreeAndAnOrderOverride) {
  const auto path = std::filesystem::temp_directory_path() / "cbtrl_cli_unseen.xml";
  std::ofstream(path) << R"(<root BTCPP_format="4" main_tree_to_execute="Door">
  <BehaviorTree ID="Door">
    <Sequence>
      <Fallback><Condition ID="DoorOpen"/><Action ID="OpenDoor" _successIf="DoorOpen"/></Fallback>
      <Fallback><Condition ID="Inside"/><Action ID="GoIn"/></Fallback>
    </Sequence>
  </BehaviorTree>
</root>)";
  json j = analyzeState(path.string(), "DoorOpen=1,Inside=0");
  EXPECT_EQ(j["active"], "GoIn");
  EXPECT_EQ(j["active_index"], 2);
  const auto r =
      runCommand(kCli + " analyze " + path.string() + " --progression GoIn,OpenDoor --state DoorOpen=0,Inside=0 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_EQ(j["progression"], json::array({"GoIn", "OpenDoor"}));
  EXPECT_EQ(j["active_index"], 2);
  std::filesystem::remove(path);
}

TEST(CliAnalyze, BadStatesAndTreesAreNamedErrors) {
  const std::string tree = kTrees + "goal_reach_2d.xml";
  auto r = runCommand(kCli + " analyze " + tree + " --state Safe=1 --json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("condition 'AtGoal' is not assigned"), std::string::npos) << r.err;
  r = runCommand(kCli + " analyze " + tree + " --state Safe=1,AtGoal=0,Lava=1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no condition 'Lava'"), std::string::npos) << r.err;
  r = runCommand(kCli + " analyze " + tree + " --state Safe=yes,AtGoal=0");
  EXPECT_NE(r.err.find("value 'yes'"), std::string::npos) << r.err;

  const auto path = std::filesystem::temp_directory_path() / "cbtrl_cli_bad.xml";
  std::ofstream(path) << "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"M\">\n  <Jump/>\n</BehaviorTree></root>";
  r = runCommand(kCli + " analyze " + path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(path.string() + ":3: node 'Jump': unknown node ID"), std::string::npos) << r.err;
  std::filesystem::remove(path);
}
