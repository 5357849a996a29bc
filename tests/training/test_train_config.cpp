#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "cbtrl/training/train_config.h"

using namespace cbtrl::training;

namespace {
const char* kMinimal = R"(
method: cbtrl
tree: trees/goal_reach_2d.xml
stages:
  - {controller: Safety, setup: Safety, under_tree: false, steps: 1000}
  - {controller: Goal, steps: 2000}
)";

const cbtrl::learner::PpoLearnerSettings& ppoOf(const TrainConfig& c) {
  return c.algorithm_settings.as<cbtrl::learner::PpoLearnerSettings>("ppo");
}

std::string errorOf(const std::string& yaml) {
  try {
    parseTrainConfig(yaml, "cfg.yaml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(TrainConfig, DefaultsAndStages) {
  const TrainConfig c = parseTrainConfig(kMinimal, "cfg.yaml");
  EXPECT_EQ(c.method, Method::Cbtrl);
  EXPECT_EQ(c.algorithm, "ppo");
  ASSERT_EQ(c.stages.size(), 2u);
  EXPECT_EQ(c.stages[0].setup, "Safety");
  EXPECT_FALSE(c.stages[0].under_tree);
  EXPECT_EQ(c.stages[1].setup, "task");
  EXPECT_EQ(c.stages[1].reward, "Goal");
  EXPECT_FLOAT_EQ(ppoOf(c).ppo.learning_rate, 3e-4f);
  EXPECT_EQ(ppoOf(c).ppo.epochs, 10);
  EXPECT_EQ(ppoOf(c).ppo.minibatch_size, 64);
}

TEST(TrainConfig, EveryStageHasANameOfItsOwn) {
  // Summaries are keyed by stage name: two stages of one controller and one set-up
  // (a reward schedule split in two) must not share one.
  const TrainConfig c = parseTrainConfig(R"(
method: btrl
tree: trees/goal_reach_2d.xml
stages:
  - {controller: Safety, setup: Safety, under_tree: false, steps: 1000}
  - {controller: Goal, setup: task, steps: 1000}
  - {controller: Goal, setup: task, steps: 1000}
  - {controller: Goal, setup: Safety, under_tree: false, steps: 1000}
  - {controller: Goal, setup: task, steps: 1000}
)",
                                         "cfg.yaml");
  std::vector<std::string> names;
  for (std::size_t i = 0; i < c.stages.size(); ++i) names.push_back(stageName(c, i));
  EXPECT_EQ(names, (std::vector<std::string>{"Safety", "Goal/task", "Goal/task#2", "Goal/Safety", "Goal/task#3"}));
  const TrainConfig minimal = parseTrainConfig(kMinimal, "cfg.yaml");
  EXPECT_EQ(stageName(minimal, 0), "Safety");
  EXPECT_EQ(stageName(minimal, 1), "Goal");
}

TEST(TrainConfig, ResolvedYamlReadsBackUnchanged) {
  TrainConfig c = parseTrainConfig(std::string(kMinimal) +
                                       "seed: 7\npenalty: 25\nppo: {hidden: [32, 16], epochs: 4}\nfeasibility: {threshold: 0.5, "
                                       "node_thresholds: {Goal: 0.25}}\n",
                                   "cfg.yaml");
  const std::string yaml = toYaml(c);
  const TrainConfig back = parseTrainConfig(yaml, "resolved.yaml");
  EXPECT_EQ(back.seed, 7u);
  EXPECT_FLOAT_EQ(back.penalty, 25.0f);
  EXPECT_EQ(ppoOf(back).hidden, (std::vector<int>{32, 16}));
  EXPECT_EQ(ppoOf(back).ppo.epochs, 4);
  EXPECT_FLOAT_EQ(back.feasibility.thresholdOf("Goal"), 0.25f);
  EXPECT_FLOAT_EQ(back.feasibility.thresholdOf("Safety"), 0.5f) << "a node without its own takes the config's";
  EXPECT_EQ(toYaml(back), yaml);
}

TEST(TrainConfig, MistakesNameTheFileAndTheKey) {
  EXPECT_NE(
      errorOf(std::string(kMinimal) + "ppo: {learnign_rate: 1}\n").find("cfg.yaml:7: ppo.learnign_rate is not a known setting"),
      std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "num_envs: many\n").find("num_envs has the wrong type"), std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "num_envs: 0\n").find("num_envs must be in [1, 4096], not 0"), std::string::npos);
  EXPECT_NE(errorOf("method: magic\n").find("method 'magic' is not one of"), std::string::npos);
  EXPECT_NE(errorOf("method: cbtrl\ntree: t.xml\n").find("stages must be a non-empty list"), std::string::npos);
  EXPECT_NE(errorOf("method: cbtrl\ntree: t.xml\nstages: [{steps: 5}]\n").find("stages[0].controller is missing"),
            std::string::npos);
  EXPECT_NE(errorOf("stages: [\n").find("malformed YAML"), std::string::npos);
  EXPECT_NE(
      errorOf(std::string(kMinimal) + "feasibility: {gamma_end: 1.5}\n").find("feasibility.gamma_end must be in (0, 1), not 1.5"),
      std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "algorithm: sac\n").find("algorithm 'sac'"), std::string::npos);
  // A key that is a map (found by fuzz_train_config: yaml-cpp's "bad conversion", no file named).
  EXPECT_NE(errorOf(std::string(kMinimal) + "? save_dataset: true\n").find("cfg.yaml:7: a key is not a name"), std::string::npos)
      << errorOf(std::string(kMinimal) + "? save_dataset: true\n");
  EXPECT_NE(errorOf(std::string(kMinimal) + "ppo: {? [1, 2]: 3}\n").find("ppo has a key that is not a name"), std::string::npos);
  // Bytes that are not printable UTF-8 (found by fuzz_train_config: written back
  // changed, so the run's config.yaml read as another config); UTF-8 in a comment is fine.
  EXPECT_NE(errorOf(std::string(kMinimal) + "env: \"goal\xff\"\n").find("cfg.yaml:7: not printable UTF-8 text"),
            std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "# \xe2\x82\n").find("cfg.yaml:7: not printable UTF-8"), std::string::npos)
      << "cut short";
  EXPECT_NE(errorOf(std::string(kMinimal) + "# \xc0\xaf\n").find("not printable UTF-8"), std::string::npos) << "overlong";
  EXPECT_EQ(errorOf(std::string(kMinimal) + "# π_2 ≥ 95% — ok\n").find("UTF-8"), std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + std::string("env: go\0al\n", 11)).find("cfg.yaml:7: not printable UTF-8"),
            std::string::npos)
      << "a NUL byte";
  EXPECT_NE(errorOf(std::string(kMinimal) + "env: \"go\\0al\"\n").find("cfg.yaml:7: a value that is not printable UTF-8"),
            std::string::npos)
      << "a NUL by an escape: " << errorOf(std::string(kMinimal) + "env: \"go\\0al\"\n");
}

TEST(TrainConfig, ValuesOutOfTheirRangeAreRefusedWithTheKeyAndLine) {
  // Each once crashed (division by zero), hung or was taken silently.
  const struct {
    const char* yaml;
    const char* expected;
  } cases[] = {
      {"dqn: {train_frequency: 0}", "cfg.yaml:7: dqn.train_frequency must be in [1, 1e+09], not 0"},
      {"dqn: {target_update_interval: 0}", "dqn.target_update_interval must be in [1"},
      {"feasibility: {target_update_interval: 0}", "feasibility.target_update_interval must be in [1"},
      {"feasibility: {ensemble: 3000}", "feasibility.ensemble must be in [1, 64], not 3000"},
      {"ppo: {gamma: 1.5}", "ppo.gamma must be in (0, 1], not 1.5"},
      {"ppo: {learning_rate: -0.001}", "ppo.learning_rate must be in (0, 1]"},
      {"feasibility: {threshold: .nan}", "feasibility.threshold must be in [-1e+06, 1e+06], not .nan"},
      {"dqn: {exploration_final: 2}", "dqn.exploration_final must be in [0, 1]"},
      {"ppo: {hidden: [64, 0]}", "ppo.hidden must be in [1, 16384], not [64, 0]"},
      {"num_envs: 100000", "num_envs must be in [1, 4096]"},
      {"evaluation: {success_target: 1.2}", "evaluation.success_target must be in [0, 1]"},
      {"ppo: {epochs: 2}\nppo: {epochs: 3}", "cfg.yaml:8: ppo is given twice"},
      {"ppo: {epochs: 2, epochs: 3}", "ppo.epochs is given twice"},
      {"feasibility: {node_thresholds: {Goal: .nan}}",
       "cfg.yaml:7: feasibility.node_thresholds.Goal must be in [-1e+06, 1e+06], not .nan"},
      {"feasibility: {node_thresholds: [0.5]}", "feasibility.node_thresholds must be a map"},
      {"feasibility: {node_thresholds: {Goal: 0.1, Goal: 0.2}}", "feasibility.node_thresholds.Goal is given twice"},
  };
  for (const auto& c : cases) {
    const std::string error = errorOf(std::string(kMinimal) + c.yaml + "\n");
    EXPECT_NE(error.find(c.expected), std::string::npos) << c.yaml << " gave: " << error;
  }
}

TEST(TrainConfig, AFileThatIsNotARegularFileIsRefused) {
  try {
    loadTrainConfig("/dev/zero");
    FAIL() << "/dev/zero was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/zero: not a regular file"), std::string::npos) << e.what();
  }
}

TEST(TrainConfig, EveryShippedConfigLoads) {
  // The range checks must not refuse what configs/ ships.
  int loaded = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(std::string(CBTRL_SOURCE_DIR) + "/configs")) {
    if (entry.path().extension() != ".yaml") continue;
    EXPECT_NO_THROW(loadTrainConfig(entry.path().string())) << entry.path();
    ++loaded;
  }
  EXPECT_GE(loaded, 6);
}

TEST(TrainConfig, ARehearsedNodeIsAnEarlierFlatStageOfTheSameController) {
  const char* base = R"(
method: btrl
tree: trees/warehouse.xml
stages:
  - {controller: Move, setup: MoveToItem, node: MoveToItem, under_tree: false, steps: 100}
  - {controller: Grasp, setup: Grasp, under_tree: false, steps: 100}
)";
  const TrainConfig ok = parseTrainConfig(
      std::string(base) +
          "  - {controller: Move, setup: MoveToGoal, node: MoveToGoal, under_tree: false, steps: 100, rehearse: [MoveToItem]}\n",
      "cfg.yaml");
  EXPECT_EQ(ok.stages[2].rehearse, std::vector<std::string>{"MoveToItem"});
  EXPECT_NE(toYaml(ok).find("rehearse: [MoveToItem]"), std::string::npos) << "the resolved config keeps it";
  for (const char* bad :
       {"  - {controller: Move, setup: MoveToGoal, node: MoveToGoal, under_tree: false, steps: 100, rehearse: [Grasp]}",
        "  - {controller: Move, setup: MoveToGoal, node: MoveToGoal, under_tree: false, steps: 100, rehearse: [MoveToGoal]}",
        "  - {controller: Move, setup: task, steps: 100, rehearse: [MoveToItem]}"}) {
    const std::string error = errorOf(std::string(base) + bad + "\n");
    EXPECT_NE(error.find("stages[2].rehearse"), std::string::npos) << bad << " gave: " << error;
  }
}

TEST(TrainConfig, AStagesRewardScalesAreReadCheckedAndWrittenBack) {
  const char* base = R"(
method: btrl
tree: trees/warehouse.xml
stages:
  - {controller: Move, setup: MoveToItem, node: MoveToItem, under_tree: false, steps: 100, reward_scales: {static_hit: 0, forklift_hit: 0.5}}
  - {controller: Grasp, setup: Grasp, under_tree: false, steps: 100}
)";
  const TrainConfig c = parseTrainConfig(base, "cfg.yaml");
  EXPECT_EQ(c.stages[0].reward_scales, (std::map<std::string, double>{{"static_hit", 0.0}, {"forklift_hit", 0.5}}));
  EXPECT_TRUE(c.stages[1].reward_scales.empty());
  const TrainConfig back = parseTrainConfig(toYaml(c), "resolved.yaml");
  EXPECT_EQ(back.stages[0].reward_scales, c.stages[0].reward_scales) << "the resolved config keeps them";
  const std::string given = "{static_hit: 0, forklift_hit: 0.5}";
  const std::string replaced = std::string(base).replace(std::string(base).find(given), given.size(), "%");
  for (const auto& [scales, expected] : std::vector<std::pair<std::string, std::string>>{
           {"{static_hit: -1}", "stages[0].reward_scales.static_hit must be in [0, 100]"},
           {"{static_hit: .nan}", "stages[0].reward_scales.static_hit must be in [0, 100]"},
           {"{static_hit: off}", "stages[0].reward_scales.static_hit has the wrong type"},
           {"{static_hit: 0, static_hit: 1}", "stages[0].reward_scales.static_hit is given twice"},
           {"[static_hit]", "stages[0].reward_scales must be a map"}}) {
    std::string yaml = replaced;
    yaml.replace(yaml.find('%'), 1, scales);
    EXPECT_NE(errorOf(yaml).find(expected), std::string::npos) << scales << " gave: " << errorOf(yaml);
  }
  const TrainConfig set = parseTrainConfig(base, "cfg.yaml", {"stages[1].reward_scales.static_hit=0.25"});
  EXPECT_EQ(set.stages[1].reward_scales, (std::map<std::string, double>{{"static_hit", 0.25}}));
}

TEST(TrainConfig, OverridesSetValuesAndAreCheckedLikeTheFilesKeys) {
  const TrainConfig c = parseTrainConfig(kMinimal, "cfg.yaml",
                                         {"ppo.learning_rate=1e-4", "stages[1].steps=5000", "stages.0.under_tree=true",
                                          "ppo.hidden=[32, 16]", "evaluation.episodes=7", "num_envs=3"});
  EXPECT_FLOAT_EQ(ppoOf(c).ppo.learning_rate, 1e-4f);
  EXPECT_EQ(c.stages[1].steps, 5000);
  EXPECT_TRUE(c.stages[0].under_tree);
  EXPECT_EQ(ppoOf(c).hidden, (std::vector<int>{32, 16}));
  EXPECT_EQ(c.eval_episodes, 7);
  EXPECT_EQ(c.num_envs, 3);
  EXPECT_NE(toYaml(c).find("steps: 5000"), std::string::npos) << "the resolved config keeps the override";

  auto errorWith = [](const std::string& set) {
    try {
      parseTrainConfig(kMinimal, "cfg.yaml", {set});
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(errorWith("ppo.gamma=1.5"), "cfg.yaml: --set ppo.gamma must be in (0, 1], not 1.5");
  EXPECT_EQ(errorWith("ppo.learnign_rate=1"), "cfg.yaml: --set ppo.learnign_rate is not a known setting");
  EXPECT_EQ(errorWith("stages[5].steps=1"), "cfg.yaml: --set stages[5].steps=1: stages has 2 elements");
  EXPECT_EQ(errorWith("num_envs"), "cfg.yaml: --set num_envs: expected KEY=VALUE");
  EXPECT_EQ(errorWith("num_envs.x=1"), "cfg.yaml: --set num_envs has the wrong type") << "num_envs: {x: 1}";
  EXPECT_EQ(errorWith("tree.x=1"), "cfg.yaml: --set tree.x=1: tree is not a map") << "tree is a path in the file";
  EXPECT_EQ(errorWith("stages[x].steps=1"), "cfg.yaml: --set stages[x].steps=1: '[x]' is not a list index");
  EXPECT_NE(errorWith("ppo.hidden=[1,").find("the value is not YAML"), std::string::npos);
  EXPECT_NE(errorWith("num_envs=many").find("cfg.yaml: --set num_envs has the wrong type"), std::string::npos);
}
