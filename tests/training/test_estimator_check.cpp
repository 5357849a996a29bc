// The estimator check's accounting, with estimators whose answer is known: one
// that allows every action and one that allows none.
#include <gtest/gtest.h>

#include "cbtrl/training/goal_reach_2d/estimator_check.h"
#include "cbtrl/training/train_config.h"

using namespace cbtrl;

namespace {

// Q(x, u) = value everywhere: every weight 0, each member's output biases `value`.
void setConstantQ(training::RunContext& run, int node, float value) {
  nn::ParameterSnapshot s = run.feasibility->snapshot(node);
  std::fill(s.values.begin(), s.values.end(), 0.0f);
  const int members = run.feasibility->estimator(node).members();
  const std::size_t per_member = s.values.size() / static_cast<std::size_t>(members);
  for (int k = 1; k <= members; ++k) {
    const auto end = s.values.begin() + static_cast<std::ptrdiff_t>(per_member * static_cast<std::size_t>(k));
    std::fill(end - 25, end, value);
  }
  s.version += 1;
  run.feasibility->load(node, s);
}

training::goal_reach_2d::EstimatorCheck checkWith(float q) {
  const auto config = training::loadTrainConfig(std::string(CBTRL_SOURCE_DIR) + "/configs/goal_reach_2d/cbtrl.yaml");
  auto run = training::makeRunContext(config);
  setConstantQ(*run, 2, q);
  training::goal_reach_2d::EstimatorCheckOptions o;
  o.episodes = 3;
  o.states_per_region = 60;
  return training::goal_reach_2d::checkEstimator(*run, o);
}

}  // namespace

TEST(EstimatorCheck, AMaskThatAllowsEverythingAllowsEveryDoomedActionAndNeverFallsBack) {
  const training::goal_reach_2d::EstimatorCheck c = checkWith(1.0f);
  ASSERT_EQ(c.rows.size(), 6u);
  EXPECT_EQ(c.rows.front().name, "visited");
  EXPECT_GT(c.rows.front().states, 0);
  long doomed = 0;
  for (const auto& r : c.rows) {
    EXPECT_EQ(r.actions, 25 * r.states) << r.name;
    EXPECT_EQ(r.allowed, r.actions) << r.name;
    EXPECT_EQ(r.allowed_infeasible, r.actions - r.feasible) << r.name;
    EXPECT_EQ(r.masked_feasible, 0) << r.name;
    EXPECT_EQ(r.fallbacks, 0) << r.name;
    if (r.name != "visited") {
      EXPECT_EQ(r.states, 60) << r.name;
    }
    doomed += r.allowed_infeasible;
  }
  EXPECT_GT(doomed, 0) << "under U at speed some actions are doomed";
}

TEST(EstimatorCheck, AMaskThatAllowsNothingFallsBackEverywhere) {
  const training::goal_reach_2d::EstimatorCheck c = checkWith(-1.0f);
  for (const auto& r : c.rows) {
    EXPECT_EQ(r.allowed, 0) << r.name;
    EXPECT_EQ(r.masked_feasible, r.feasible) << r.name;
    EXPECT_EQ(r.fallbacks, r.states) << r.name;
    EXPECT_LE(r.wrong_fallbacks, r.savable_fallbacks) << r.name;
    EXPECT_LE(r.savable_fallbacks, r.fallbacks) << r.name;
  }
  const auto& left = c.rows.back();
  EXPECT_EQ(left.name, "left_passage");
  EXPECT_GT(left.feasible, 0) << "beside the slope most states are feasible";
}
