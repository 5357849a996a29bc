// The true feasibility of C_Goal on goal-reach-2d: braking distances worked out
// by hand, the slope, and witnesses replayed on the Box2D environment.
#include <gtest/gtest.h>

#include <random>

#include "cbtrl/envs/goal_reach_2d.h"
#include "cbtrl/envs/goal_reach_2d_feasibility.h"

using namespace cbtrl::envs;
using F = GoalReach2dFeasibility;
using C = GoalReach2dConstants;

TEST(GoalReach2dFeasibility, TheLavaAndTheSlopeAreInfeasibleAndStandingFarFromThemIsNot) {
  EXPECT_FALSE(F::feasible({14, 5, 0, 0})) << "in U";
  EXPECT_FALSE(F::feasible({5, 5, 0, 0})) << "on L: carried into U whatever the agent does";
  EXPECT_FALSE(F::feasible({2.0, 3.0, -1.5, -1.5})) << "L's corner is L";
  for (const bool ok : F::feasibleActions({5, 5, 0, 0})) EXPECT_FALSE(ok);
  EXPECT_TRUE(F::feasible({14, 1, 0, 0}));
  EXPECT_TRUE(F::feasible({10, 9, 1.5, -1.5}));
  for (const bool ok : F::feasibleActions({14, 1, 0, 0})) EXPECT_TRUE(ok);
}

TEST(GoalReach2dFeasibility, BrakingDistanceBelowTheLava) {
  // Up at 1.5 m/s, full braking (-2 m/s^2) gives 1.1, 0.7, 0.3, -0.1 m/s: the agent
  // rises 0.22 + 0.14 + 0.06 = 0.42 m before it turns, so U's edge at y = 3 is
  // reached from y > 2.58.
  EXPECT_TRUE(F::feasible({14, 2.55, 0, 1.5}));
  EXPECT_FALSE(F::feasible({14, 2.61, 0, 1.5}));
  // Just under the edge, moving up at 0.3 m/s: only a_y = -2 (vy -0.1) stays out.
  const auto at = F::feasibleActions({14, 2.99, 0, 0.3});
  for (int a = 0; a < 25; ++a) EXPECT_EQ(at[a], C::accelY(a) == -2) << "action " << a;
  // At U's right edge the agent can also leave sideways: at x = 18.2 nothing is
  // below it, and standing in the corridor beside U is safe.
  EXPECT_TRUE(F::feasible({18.2, 2.99, 0, 0.3}));
  EXPECT_TRUE(F::feasible({19, 5, 0, 0}));
  EXPECT_FALSE(F::feasible({18.3, 5, -1.5, 0})) << "towards U at full speed, 0.3 m from it";
}

TEST(GoalReach2dFeasibility, TheLeftPassageIsFeasibleUnlessTheAgentRunsOntoTheSlope) {
  // Right at 1.5 m/s from x = 1.5: braking stops at 1.92, short of L at x = 2.
  EXPECT_TRUE(F::feasible({1.5, 5, 1.5, 0}));
  EXPECT_FALSE(F::feasible({1.7, 5, 1.5, 0}));
  EXPECT_TRUE(F::feasible({1.0, 5, 0, 0}));
}

TEST(GoalReach2dFeasibility, EveryActionAnswersForTheStateItLeadsTo) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(0, 20), uy(0, 10), uv(-1.5, 1.5);
  int feasible_pairs = 0;
  for (int i = 0; i < 40; ++i) {
    const GoalReach2dState s{ux(rng), uy(rng), uv(rng), uv(rng)};
    const auto actions = F::feasibleActions(s);
    for (int a = 0; a < 25; ++a) {
      const bool off_rectangle = !(s.x >= 2 && s.x <= 18 && s.y >= 3 && s.y <= 7);
      EXPECT_EQ(actions[a], off_rectangle && F::feasible(F::step(s, a))) << "state " << i << " action " << a;
      feasible_pairs += actions[a];
    }
  }
  EXPECT_GT(feasible_pairs, 0);
  EXPECT_LT(feasible_pairs, 40 * 25);
}

TEST(GoalReach2dFeasibility, WitnessesKeepTheBox2dAgentOffTheLavaAndTheSlope) {
  // The oracle's witness, replayed on the environment itself: Box2D must agree.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(0, 20), uy(0, 10), uv(-1.5, 1.5);
  GoalReach2d env;
  std::array<float, 4> obs{};
  std::array<float, 3> rewards{};
  int replayed = 0;
  for (int i = 0; i < 400; ++i) {
    const GoalReach2dState s{ux(rng), uy(rng), uv(rng), uv(rng)};
    std::vector<int> witness;
    if (!F::feasible(s, &witness)) continue;
    ASSERT_EQ(witness.size(), static_cast<std::size_t>(F::kHorizon));
    env.setState(s.x, s.y, s.vx, s.vy);
    GoalReach2dState model = s;
    for (const int a : witness) {
      env.step(a, obs, rewards);
      model = F::step(model, a);
      EXPECT_NEAR(env.x(), model.x, 0.05);
      EXPECT_NEAR(env.y(), model.y, 0.05);
      EXPECT_FALSE(C::inUnsafe(env.x(), env.y()) || C::onSlope(env.x(), env.y()))
          << "state " << i << " (" << s.x << ", " << s.y << ", " << s.vx << ", " << s.vy << ")";
    }
    ++replayed;
  }
  EXPECT_GT(replayed, 200);
}
