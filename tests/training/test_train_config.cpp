#include <gtest/gtest.h>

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
  EXPECT_FLOAT_EQ(c.ppo.ppo.learning_rate, 3e-4f);
  EXPECT_EQ(c.ppo.ppo.epochs, 10);
  EXPECT_EQ(c.ppo.ppo.minibatch_size, 64);
}

TEST(TrainConfig, ResolvedYamlReadsBackUnchanged) {
  TrainConfig c = parseTrainConfig(std::string(kMinimal) + "seed: 7\npenalty: 25\nppo: {hidden: [32, 16], epochs: 4}\n",
                                   "cfg.yaml");
  const std::string yaml = toYaml(c);
  const TrainConfig back = parseTrainConfig(yaml, "resolved.yaml");
  EXPECT_EQ(back.seed, 7u);
  EXPECT_FLOAT_EQ(back.penalty, 25.0f);
  EXPECT_EQ(back.ppo.hidden, (std::vector<int>{32, 16}));
  EXPECT_EQ(back.ppo.ppo.epochs, 4);
  EXPECT_EQ(toYaml(back), yaml);
}

TEST(TrainConfig, MistakesNameTheFileAndTheKey) {
  EXPECT_NE(errorOf(std::string(kMinimal) + "ppo: {learnign_rate: 1}\n").find("cfg.yaml:7: ppo.learnign_rate is not a known setting"),
            std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "num_envs: many\n").find("num_envs has the wrong type"), std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "num_envs: 0\n").find("num_envs must be positive"), std::string::npos);
  EXPECT_NE(errorOf("method: magic\n").find("method 'magic' is not one of"), std::string::npos);
  EXPECT_NE(errorOf("method: cbtrl\ntree: t.xml\n").find("stages must be a non-empty list"), std::string::npos);
  EXPECT_NE(errorOf("method: cbtrl\ntree: t.xml\nstages: [{steps: 5}]\n").find("stages[0].controller is missing"),
            std::string::npos);
  EXPECT_NE(errorOf("stages: [\n").find("malformed YAML"), std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "feasibility: {gamma_end: 1.5}\n").find("gamma_start and gamma_end"),
            std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "algorithm: sac\n").find("algorithm 'sac'"), std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "feasibility: {expectile: 1}\n").find("feasibility.expectile must be in (0, 1)"),
            std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "feasibility: {boundary_fraction: 0.5, hard_fraction: 0.75}\n")
                .find("boundary_fraction and hard_fraction must be >= 0 with a sum <= 1"),
            std::string::npos);
}
