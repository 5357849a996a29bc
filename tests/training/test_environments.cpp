// The environment registry: what a program finds by name once it registered the
// project's environments (tests/support/registered_environments.cpp does, as the
// programs' mains do), and what it refuses.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "cbtrl/training/environments.h"
#include "cbtrl/training/evaluation.h"
#include "cbtrl/training/registered_environments.h"
#include "cbtrl/training/trainer.h"
#include "../support/line_walk.h"

using namespace cbtrl;
using test::LineWalk;

TEST(Environments, ANewEnvironmentTrainsOnceRegisteredAndItsEvaluationFigureIsDrawn) {
  // One registration, no shared file edited: `cbtrl train`'s Trainer runs it, and
  // its hook draws the final evaluation.
  int figures = 0;
  long figure_episodes = 0;
  training::EnvironmentEntry entry;
  entry.name = "line_walk";
  entry.make = [] { return std::make_unique<LineWalk>(); };
  entry.evaluation_figure = [&](const training::EvaluationFigure& f, const training::EvalResult& r) {
    ++figures;
    figure_episodes = r.episodes;
    EXPECT_EQ(f.path.filename(), "trajectories.png");
    EXPECT_EQ(f.progression_names, (std::vector<std::string>{"Walk"}));
  };
  training::registerEnvironment(entry);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("cbtrl-line-walk-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "line_walk.xml") << test::kLineWalkTree;
  const training::TrainConfig config = training::parseTrainConfig(R"(
method: btrl
env: line_walk
tree: line_walk.xml
num_envs: 4
rollout_steps: 64
stages:
  - {controller: Walk, steps: 4096}
ppo: {batch_transitions: 256, minibatch_size: 64, epochs: 4, hidden: [16, 16]}
evaluation: {episodes: 5, every: 100000, final_episodes: 20}
)",
                                                                  (dir / "config.yaml").string());
  const training::TrainSummary summary = training::Trainer(config, dir / "run").run();
  EXPECT_EQ(summary.final_eval.episodes, 20);
  EXPECT_GE(summary.final_eval.success_rate, 0.9) << "five steps forward";
  EXPECT_EQ(figures, 1);
  EXPECT_EQ(figure_episodes, 20);
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "eval.json"));
  std::filesystem::remove_all(dir);
}

TEST(Environments, EachRegisteredEnvironmentIsBuiltByItsNameWithItsHooks) {
  training::registerEnvironments();  // a second call (after the static one) adds nothing
  const std::vector<std::string> names = training::environmentNames();
  ASSERT_GE(names.size(), 2u);
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + 2), (std::vector<std::string>{"goal_reach_2d", "warehouse"}));
  const training::EnvironmentEntry& goal_reach = training::environment("goal_reach_2d");
  EXPECT_EQ(goal_reach.make()->spec().name, "goal_reach_2d");
  EXPECT_TRUE(goal_reach.evaluation_figure && goal_reach.run_figures && goal_reach.check_estimator);
  const training::EnvironmentEntry& warehouse = training::environment("warehouse");
  EXPECT_EQ(warehouse.make()->spec().observation_names.size(), 37u);
  EXPECT_TRUE(warehouse.evaluation_figure);
  EXPECT_FALSE(warehouse.check_estimator) << "its true feasibility is not known: check-estimator wants a dataset";
}

TEST(Environments, AnUnknownNameListsTheKnownAndANameIsRegisteredOnce) {
  try {
    training::environment("nowhere");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("unknown environment 'nowhere' (known: goal_reach_2d, warehouse", 0), 0u) << e.what();
  }
  const std::vector<std::string> names_before = training::environmentNames();
  training::EnvironmentEntry twice = training::environment("warehouse");
  EXPECT_THROW(training::registerEnvironment(twice), std::logic_error);
  training::EnvironmentEntry nameless;
  nameless.make = twice.make;
  EXPECT_THROW(training::registerEnvironment(nameless), std::logic_error);
  EXPECT_EQ(training::environmentNames(), names_before);
}
