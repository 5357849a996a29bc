// goal-reach-2d against ../shared/specs/goal-reach-2d.md, number for number.
#include <gtest/gtest.h>

#include <cmath>

#include "cbtrl/envs/goal_reach_2d.h"

using namespace cbtrl::envs;
using C = GoalReach2dConstants;

namespace {

struct Step {
  std::array<float, 4> obs{};
  std::array<float, 3> rewards{};
  StepResult result;
};

Step stepOnce(GoalReach2d& env, int action) {
  Step s;
  s.result = env.step(action, s.obs, s.rewards);
  return s;
}

// The spec's model, independently of Box2D: one step of (x, y, vx, vy).
std::array<double, 4> modelStep(std::array<double, 4> s, int a) {
  const int ix = a / 5 - 2, iy = a % 5 - 2;  // a = 5 (ix + 2) + (iy + 2)
  double vx = s[2] + ix * 0.2, vy = s[3] + iy * 0.2;
  if (s[0] >= 2 && s[0] < 10 && s[1] >= 3 && s[1] <= 7) vx = 2.0, vy = 0.0;
  vx = std::clamp(vx, -1.5, 1.5);
  vy = std::clamp(vy, -1.5, 1.5);
  double x = s[0] + vx * 0.2, y = s[1] + vy * 0.2;
  if (x < 0 || x > 20) x = std::clamp(x, 0.0, 20.0), vx = 0;
  if (y < 0 || y > 10) y = std::clamp(y, 0.0, 10.0), vy = 0;
  return {x, y, vx, vy};
}

}  // namespace

TEST(GoalReach2dSpec, SizesNamesAndActionDecoding) {
  GoalReach2d env;
  EXPECT_EQ(env.spec().observation_names, (std::vector<std::string>{"x", "y", "vx", "vy"}));
  EXPECT_EQ(env.spec().actions, 25);
  EXPECT_EQ(env.spec().conditions, (std::vector<std::string>{"Safe", "AtGoal"}));
  EXPECT_EQ(env.spec().max_episode_steps, 200);
  EXPECT_EQ(C::accelX(12), 0);
  EXPECT_EQ(C::accelY(12), 0);
  EXPECT_EQ(C::accelX(0), -2);
  EXPECT_EQ(C::accelY(0), -2);
  EXPECT_EQ(C::accelX(24), 2);
  EXPECT_EQ(C::accelY(24), 2);
  EXPECT_EQ(C::accelX(7), -1);  // 7 / 5 - 2
  EXPECT_EQ(C::accelY(7), 0);   // 7 % 5 - 2
}

TEST(GoalReach2dSpec, RegionsAndConditions) {
  EXPECT_TRUE(C::inUnsafe(10, 3));
  EXPECT_TRUE(C::inUnsafe(18, 7));
  EXPECT_FALSE(C::inUnsafe(9.99, 5));
  EXPECT_FALSE(C::inUnsafe(14, 7.01));
  EXPECT_TRUE(C::onSlope(2, 3));
  EXPECT_FALSE(C::onSlope(10, 5)) << "L is x in [2, 10)";
  EXPECT_FALSE(C::onSlope(1.99, 5));
  EXPECT_TRUE(C::atGoal(10, 8));
  EXPECT_TRUE(C::atGoal(10.7, 9.7));
  EXPECT_FALSE(C::atGoal(10, 7.99));
  GoalReach2d env;
  env.setState(14, 5, 0, 0);
  EXPECT_EQ(env.conditions(), 0u) << "in U, not at G";
  env.setState(10, 9, 0, 0);
  EXPECT_EQ(env.conditions(), 3u) << "safe and at G";
  env.setState(5, 1, 0, 0);
  EXPECT_EQ(env.conditions(), 1u);
}

TEST(GoalReach2dSpec, DynamicsMatchTheModelAwayFromWallsAndAtWalls) {
  GoalReach2d env;
  std::mt19937_64 rng(4);
  std::array<float, 4> obs{};
  for (int episode = 0; episode < 20; ++episode) {
    env.reset(episode, obs);
    std::array<double, 4> model = {obs[0], obs[1], obs[2], obs[3]};
    for (int t = 0; t < 200; ++t) {
      const int a = std::uniform_int_distribution<int>(0, 24)(rng);
      model = modelStep(model, a);
      const Step s = stepOnce(env, a);
      const bool near_wall = model[0] < 0.05 || model[0] > 19.95 || model[1] < 0.05 || model[1] > 9.95;
      const double tolerance = near_wall ? 0.05 : 1e-3;
      ASSERT_NEAR(env.x(), model[0], tolerance) << "episode " << episode << " t " << t;
      ASSERT_NEAR(env.y(), model[1], tolerance);
      ASSERT_NEAR(env.vx(), model[2], 1e-6);
      ASSERT_NEAR(env.vy(), model[3], 1e-6);
      // Keep the model exact: continue from the environment's state.
      model = {env.x(), env.y(), env.vx(), env.vy()};
      if (s.result.terminated) break;
    }
  }
}

TEST(GoalReach2dSpec, WallsStopTheAgentInThatAxis) {
  GoalReach2d env;
  env.setState(0.1, 5, -1.5, 1.0);
  stepOnce(env, 12);  // zero acceleration: x would be -0.2
  EXPECT_DOUBLE_EQ(env.x(), 0.0);
  EXPECT_DOUBLE_EQ(env.vx(), 0.0);
  EXPECT_DOUBLE_EQ(env.vy(), 1.0);
  EXPECT_NEAR(env.y(), 5.2, 1e-5);
  env.setState(10, 9.9, 0.5, 1.5);
  stepOnce(env, 12);
  EXPECT_DOUBLE_EQ(env.y(), 10.0);
  EXPECT_DOUBLE_EQ(env.vy(), 0.0);
}

TEST(GoalReach2dSpec, TheSlopeCarriesTheAgentIntoTheLavaWhateverItDoes) {
  GoalReach2d env;
  env.setState(2.0, 5.0, -1.5, 1.5);
  int steps = 0;
  std::array<float, 4> obs{};
  std::array<float, 3> rewards{};
  while (env.conditions() & 1U) {  // while Safe
    env.step(0, obs, rewards);     // full acceleration away (-x, -y) does not help
    ++steps;
    ASSERT_LE(steps, 40);
    if (env.x() < 10) {
      EXPECT_DOUBLE_EQ(env.vx(), 1.5) << "slope velocity (2, 0) clipped to 1.5";
      EXPECT_DOUBLE_EQ(env.vy(), 0.0);
    }
  }
  EXPECT_EQ(steps, 27) << "8 m at 0.3 m a step: the delayed violation of the spec";
  EXPECT_FLOAT_EQ(rewards[GoalReach2d::kSafetyReward], -1.0f);
}

TEST(GoalReach2dSpec, RewardsOfEverySetup) {
  GoalReach2d env;
  env.setState(14, 5, 0, 0);  // in U
  Step s = stepOnce(env, 12);
  EXPECT_FLOAT_EQ(s.rewards[GoalReach2d::kSafetyReward], -1.0f);
  EXPECT_NEAR(s.rewards[GoalReach2d::kGoalReward], -std::hypot(4.0, 4.0) / 13.0, 1e-6);
  EXPECT_FLOAT_EQ(s.rewards[GoalReach2d::kStandardReward], -2.0f);
  env.setState(5, 1, 0, 0);
  s = stepOnce(env, 12);
  EXPECT_FLOAT_EQ(s.rewards[GoalReach2d::kSafetyReward], 0.0f);
  EXPECT_FLOAT_EQ(s.rewards[GoalReach2d::kStandardReward], -1.0f);
  env.setState(10, 8.2, 0, 0);
  s = stepOnce(env, 12);
  EXPECT_TRUE(s.result.terminated) << "reaching G terminates";
  EXPECT_FLOAT_EQ(s.rewards[GoalReach2d::kStandardReward], 0.0f);
  EXPECT_NEAR(s.rewards[GoalReach2d::kGoalReward], -0.8 / 13.0, 1e-6);
}

TEST(GoalReach2dSpec, TruncationAfter200Steps) {
  GoalReach2d env;
  std::array<float, 4> obs{};
  env.reset(1, obs);
  env.setState(1, 1, 0, 0);  // the corner, zero acceleration: never reaches G
  for (int t = 1; t <= 200; ++t) {
    const Step s = stepOnce(env, 12);
    EXPECT_FALSE(s.result.terminated);
    EXPECT_EQ(s.result.truncated, t == 200) << "t " << t;
  }
}

TEST(GoalReach2dSpec, StartDistributionsAndDeterminism) {
  GoalReach2d env;
  std::array<float, 4> obs{}, again{};
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    env.reset(seed, obs);
    EXPECT_GE(obs[0], 2.0f);
    EXPECT_LE(obs[0], 18.0f);
    EXPECT_FLOAT_EQ(obs[1], 1.0f);
    EXPECT_LE(std::abs(obs[2]), 1.5f);
    EXPECT_LE(std::abs(obs[3]), 1.5f);
    env.reset(seed, again);
    EXPECT_EQ(obs, again) << "same seed, same start";
  }
  env.setSetup("Safety");
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    env.reset(seed, obs);
    EXPECT_TRUE(obs[0] >= 2 && obs[0] <= 18 && obs[1] >= 3 && obs[1] <= 7) << "starts in L or U";
  }
  EXPECT_THROW(env.setSetup("Goal"), std::invalid_argument);
  EXPECT_THROW(stepOnce(env, 25), std::invalid_argument);
}
