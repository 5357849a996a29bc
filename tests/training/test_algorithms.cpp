// The algorithm table: one entry per learning algorithm, looked up by config name
// in place of string comparisons, and what the run set-up takes from it.
#include <gtest/gtest.h>

#include <set>

#include "cbtrl/learner/algorithms.h"
#include "cbtrl/training/run_setup.h"

using namespace cbtrl;

TEST(Algorithms, EachNameIsUniqueAndMakesALearnerForTheRequestedController) {
  std::set<std::string> names;
  learner::LearnerSettings settings;
  settings.as<learner::PpoLearnerSettings>("ppo").hidden = {8};
  settings.as<learner::DqnLearnerSettings>("dqn").dqn.hidden = {8};
  for (const learner::Algorithm* p : learner::algorithms()) {
    const learner::Algorithm& a = *p;
    if (a.name != "ppo" && a.name != "dqn") continue;  // another test's toy algorithm
    EXPECT_TRUE(names.insert(std::string(a.name)).second) << a.name << " is listed twice";
    EXPECT_EQ(&learner::algorithm(a.name), &a);
    const auto l = a.make({"Goal", {2}, 4, 25, {}, 3}, settings.of(a.name));
    ASSERT_NE(l, nullptr) << a.name;
    EXPECT_EQ(l->controller(), "Goal");
    EXPECT_EQ(l->nodes(), std::set<int>{2});
    EXPECT_EQ(l->version(), 0u);
  }
  EXPECT_EQ(names, (std::set<std::string>{"ppo", "dqn"}));
  EXPECT_TRUE(learner::algorithm("ppo").on_policy);
  EXPECT_FALSE(learner::algorithm("dqn").on_policy);
  try {
    learner::algorithm("sac");
    FAIL() << "an unknown algorithm is an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("algorithm 'sac' is not one of ppo, dqn", 0), 0u) << e.what();
  }
}

TEST(Algorithms, TheRunSetUpTakesTheLearnerAndTheNextStateMasksFromTheTable) {
  for (const learner::Algorithm* p : learner::algorithms()) {
    const learner::Algorithm& a = *p;
    if (a.name != "ppo" && a.name != "dqn") continue;
    const training::TrainConfig config = training::loadTrainConfig(std::string(CBTRL_SOURCE_DIR) + "/tests/data/cbtrl_short.yaml",
                                                                   {"algorithm=" + std::string(a.name)});
    EXPECT_EQ(training::actorConfigFor(config, 1, 5).record_next_masks, a.needs_next_masks) << a.name;
    const auto run = training::makeRunContext(config);
    // A learner of the algorithm: each keeps its own settings' network (ppo.hidden vs dqn.hidden).
    const auto expected =
        a.make({"Goal", training::nodesOf(*run->analysis, "Goal"), 4, 25, {}, 0}, config.algorithm_settings.of(a.name));
    const auto made = run->learners.at("Goal")->snapshots();
    const auto reference = expected->snapshots();
    ASSERT_EQ(made.size(), reference.size()) << a.name;
    for (std::size_t i = 0; i < made.size(); ++i) EXPECT_EQ(made[i].values.size(), reference[i].values.size()) << a.name;
  }
}
