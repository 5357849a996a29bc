// The environment registry: what a program finds by name once it registered the
// project's environments (tests/support/registered_environments.cpp does, as the
// programs' mains do), and what it refuses.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "cbtrl/training/environments.h"
#include "cbtrl/training/registered_environments.h"

using namespace cbtrl;

TEST(Environments, EachRegisteredEnvironmentIsBuiltByItsNameWithItsHooks) {
  training::registerEnvironments();  // a second call (after the static one) adds nothing
  EXPECT_EQ(training::environmentNames(), (std::vector<std::string>{"goal_reach_2d", "warehouse"}));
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
    EXPECT_STREQ(e.what(), "unknown environment 'nowhere' (known: goal_reach_2d, warehouse)");
  }
  training::EnvironmentEntry twice = training::environment("warehouse");
  EXPECT_THROW(training::registerEnvironment(twice), std::logic_error);
  training::EnvironmentEntry nameless;
  nameless.make = twice.make;
  EXPECT_THROW(training::registerEnvironment(nameless), std::logic_error);
  EXPECT_EQ(training::environmentNames().size(), 2u);
}
