// The warehouse on Bullet (../shared/specs/warehouse.md): the action encoding, the
// observation's frames and scales, driving and collisions, grasp and release,
// placing, the forklift, the conditions' thresholds, and seeded determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <vector>

#include "cbtrl/envs/warehouse.h"
#include "cbtrl/envs/distance_field.h"

using namespace cbtrl::envs;
using C = WarehouseConstants;

namespace {

constexpr double kPi = 3.141592653589793;
int act(int left, int right, int pitch = 0, int yaw = 0, int ext = 0, bool suction = false) {
  return C::encode({left, right, pitch, yaw, ext, suction});
}

struct Episode {
  Warehouse env;
  std::vector<float> obs = std::vector<float>(C::kObservations);
  std::vector<float> rewards = std::vector<float>(4);
  explicit Episode(const std::string& setup, std::uint64_t seed = 1) {
    env.setSetup(setup);
    env.reset(seed, obs);
  }
  StepResult step(int a) { return env.step(a, obs, rewards); }
  bool condition(int bit) const { return env.conditions() >> bit & 1; }
  void farForklift() { env.placeForklift(15, 0.9, 0, true); }  // frozen in the bottom aisle, far from most of the floor
};

// Arm joints that put the cup at world point p.
std::array<double, 3> armFor(const Warehouse& env, std::array<double, 3> p) {
  const auto b = env.base();
  const double dx = p[0] - b.x, dy = p[1] - b.y, dz = p[2] - C::kPivotHeight;
  const double ext = std::sqrt(dx * dx + dy * dy + dz * dz);
  return {std::atan2(dy, dx) - b.yaw, std::asin(dz / ext), ext};
}

}  // namespace

TEST(Warehouse, ActionsAreMixedRadixOverFiveLevelsAndSuction) {
  const auto lowest = C::decode(0);
  EXPECT_EQ(lowest.left, -2);
  EXPECT_EQ(lowest.extension, -2);
  EXPECT_FALSE(lowest.suction);
  const auto highest = C::decode(6249);
  EXPECT_EQ(highest.left, 2);
  EXPECT_EQ(highest.right, 2);
  EXPECT_EQ(highest.pitch, 2);
  EXPECT_EQ(highest.yaw, 2);
  EXPECT_EQ(highest.extension, 2);
  EXPECT_TRUE(highest.suction);
  // a = l + 5 r + 25 p + 125 y + 625 e + 3125 s with level indices 0..4.
  const auto c = C::decode(3 + 5 * 1 + 25 * 4 + 125 * 0 + 625 * 2 + 3125);
  EXPECT_EQ(c.left, 1);
  EXPECT_EQ(c.right, -1);
  EXPECT_EQ(c.pitch, 2);
  EXPECT_EQ(c.yaw, -2);
  EXPECT_EQ(c.extension, 0);
  EXPECT_TRUE(c.suction);
  for (int a = 0; a < C::kActions; ++a) ASSERT_EQ(C::encode(C::decode(a)), a);
  EXPECT_THROW(C::decode(6250), std::out_of_range);
  EXPECT_THROW(C::decode(-1), std::out_of_range);
  Episode r("task");
  EXPECT_THROW(r.step(6250), std::out_of_range);
}

TEST(Warehouse, ObservationsAreInTheBodyFrameScaledAndClipped) {
  Episode r("task");
  r.farForklift();
  r.env.placeBase(6, 2.25, kPi / 2);  // facing +y
  r.env.setArm(0, 0, 0.5);
  r.step(act(0, 0));
  const auto& o = r.obs;
  ASSERT_EQ(o.size(), 37u);
  // The cup 0.5 ahead of the base along its heading: body x, at the pivot height.
  EXPECT_NEAR(o[1], 0.5, 1e-3);
  EXPECT_NEAR(o[2], 0.0, 1e-3);
  EXPECT_NEAR(o[3], C::kPivotHeight - (C::kBaseHeight / 2 + 0.01), 1e-3);
  // (item - base) / 3 in the body frame, clipped to length 1.
  const auto b = r.env.base();
  const auto item = r.env.item();
  const double wx = item[0] - b.x, wy = item[1] - b.y;
  double bx = (std::cos(b.yaw) * wx + std::sin(b.yaw) * wy) / 3, by = (-std::sin(b.yaw) * wx + std::cos(b.yaw) * wy) / 3;
  double bz = (item[2] - (C::kBaseHeight / 2 + 0.01)) / 3;
  const double n = std::sqrt(bx * bx + by * by + bz * bz);
  if (n > 1) bx /= n, by /= n, bz /= n;
  EXPECT_NEAR(o[10], bx, 1e-3);
  EXPECT_NEAR(o[11], by, 1e-3);
  EXPECT_NEAR(o[12], bz, 1e-3);
  // Base position / 18 in the warehouse frame; Euler angles / pi.
  EXPECT_NEAR(o[31], 6.0 / 18, 1e-3);
  EXPECT_NEAR(o[32], 2.25 / 18, 1e-3);
  EXPECT_NEAR(o[36], 0.5, 1e-3);
  for (int k = 1; k < 37; k += 3) {
    EXPECT_LE(std::sqrt(o[k] * o[k] + o[k + 1] * o[k + 1] + o[k + 2] * o[k + 2]), 1.0 + 1e-5) << "vector at " << k;
  }
  EXPECT_EQ(o[0], 0.0f) << "nothing grasped";
}

// Drives from x = 29 into the wall at x = 30 and returns Move's reward at the hit.
float moveRewardAtWallHit(Episode& r) {
  r.farForklift();
  r.env.placeBase(29.0, 9.0, 0);
  for (int k = 0; k < 20; ++k) {
    r.step(act(2, 2));
    if (r.env.hitStatic()) return r.rewards[Warehouse::kMoveReward];
  }
  ADD_FAILURE() << "the base never reached the wall";
  return 0;
}

TEST(Warehouse, AStageCanScaleTheHitPenaltiesAndNamesWhatItCannotScale) {
  Episode full("task"), off("task"), half("task");
  off.env.setRewardScale("static_hit", 0);
  half.env.setRewardScale("static_hit", 0.5);
  const float with_hit = moveRewardAtWallHit(full), without = moveRewardAtWallHit(off), halved = moveRewardAtWallHit(half);
  // Only the hit's -0.1 changes: the same steps earn the same progress.
  EXPECT_NEAR(with_hit - without, -0.1f, 1e-4f);
  EXPECT_NEAR(halved - without, -0.05f, 1e-4f);
  const auto& terms = full.env.spec().reward_terms;
  EXPECT_EQ(terms, (std::vector<std::string>{"static_hit", "forklift_hit", "drop", "forklift_zone", "forklift_clearance"}));
  EXPECT_THROW(full.env.setRewardScale("progress", 0), std::invalid_argument);
  EXPECT_THROW(full.env.setRewardScale("static_hit", -1), std::invalid_argument);
  EXPECT_THROW(full.env.setRewardScale("forklift_hit", std::nan("")), std::invalid_argument);
}

// Move's reward over `steps` steps of both wheels at `level`, the base at (15, y0)
// facing -y and a frozen forklift straight above it (its near edge `gap` away).
struct ClearanceDrive {
  double moved = 0;   // how far the base went in -y
  double reward = 0;  // Move's reward, summed
};
ClearanceDrive driveFromForklift(double scale, double gap, int level, int steps) {
  Episode r("MoveToGoal", 5);
  r.env.setRewardScale("forklift_clearance", scale);
  const double y0 = 9.0;
  r.env.placeBase(15, y0, -kPi / 2);
  r.env.placeForklift(15, y0 + 0.6 + gap, 0, true);  // yaw 0: its 1.2 m side faces the base
  ClearanceDrive d;
  for (int k = 0; k < steps; ++k) {
    r.step(act(level, level, 0, 0, 0, true));
    d.reward += r.rewards[Warehouse::kMoveReward];
  }
  d.moved = y0 - r.env.base().y;
  return d;
}

TEST(Warehouse, TheClearancePotentialPaysForGettingOutOfTheForkliftsWayAndNothingFarFromIt) {
  // 1.5 m beyond Safe's 3.7, inside the potential's 4 m: driving away earns
  // 0.5 * scale * (metres gained) / 4 more than the paper's reward, to the step.
  const ClearanceDrive plain = driveFromForklift(0, 5.2, 2, 10), shaped = driveFromForklift(2, 5.2, 2, 10);
  ASSERT_GT(plain.moved, 0.5);
  EXPECT_NEAR(shaped.moved, plain.moved, 1e-9) << "the term changes the reward, not the physics";
  EXPECT_NEAR(shaped.reward - plain.reward, 0.5 * 2 * plain.moved / C::kClearanceReach, 1e-4);
  // Towards the forklift it costs the same; beyond 3.7 + 4 m it is flat.
  const ClearanceDrive toward0 = driveFromForklift(0, 5.2, -2, 10), toward = driveFromForklift(2, 5.2, -2, 10);
  EXPECT_NEAR(toward.reward - toward0.reward, 0.5 * 2 * toward0.moved / C::kClearanceReach, 1e-4);
  EXPECT_LT(toward.reward, toward0.reward);
  const ClearanceDrive far0 = driveFromForklift(0, 8.0, 2, 10), far = driveFromForklift(2, 8.0, 2, 10);
  EXPECT_NEAR(far.reward, far0.reward, 1e-6);
  Episode r("MoveToGoal");
  EXPECT_THROW(r.env.setRewardScale("forklift_clearance", -1), std::invalid_argument);
}

TEST(Warehouse, TheBaseDrivesAndTurnsAsCommandedAndWallsStopIt) {
  Episode r("task");
  r.farForklift();
  r.env.placeBase(15, 9, 0);                       // the middle cross-aisle
  for (int k = 0; k < 10; ++k) r.step(act(2, 2));  // both wheels +1 m/s for 1 s
  EXPECT_NEAR(r.env.base().x, 16.0, 0.02);
  EXPECT_NEAR(r.env.base().y, 9.0, 0.02);
  r.env.placeBase(15, 9, 0);
  for (int k = 0; k < 10; ++k) r.step(act(-1, 1));  // 0.5 m/s each way over a 0.5 m track: 2 rad/s
  EXPECT_NEAR(r.env.base().yaw, 2.0, 0.02);
  EXPECT_NEAR(r.env.base().x, 15.0, 0.02);
  // Into the wall at x = 30: the base stops at it, and Move is penalised for the
  // hit, not again for every step it keeps pressing against the wall.
  r.env.placeBase(29.0, 9.0, 0);
  int hits = 0, contacts = 0;
  float hit_reward = 0, pressing_reward = -1;
  for (int k = 0; k < 20; ++k) {
    r.step(act(2, 2));
    if (!r.env.hitStatic()) continue;
    if (contacts++ == 0) {
      hit_reward = r.rewards[Warehouse::kMoveReward];
      ++hits;
    } else {
      pressing_reward = std::min(pressing_reward < -0.5f ? 1.0f : pressing_reward, r.rewards[Warehouse::kMoveReward]);
    }
  }
  EXPECT_EQ(hits, 1);
  EXPECT_GT(contacts, 5) << "it keeps pressing against the wall";
  EXPECT_LT(hit_reward, -0.05f);
  EXPECT_GT(pressing_reward, -0.01f) << "resting against the wall is not hit again";
  EXPECT_LT(r.env.base().x, 30.0 - C::kBaseLength / 2 + 0.02);
  EXPECT_GT(r.env.base().x, 30.0 - C::kBaseLength / 2 - 0.05);
}

// A Grasp start next to the table, with the item's top within the arm's reach.
std::uint64_t graspSeedWithinReach() {
  for (std::uint64_t seed = 3;; ++seed) {
    Episode g("Grasp", seed);
    const auto item = g.env.item();
    if (armFor(g.env, {item[0], item[1], item[2] + C::kItemSize / 2 + 0.1})[2] <= C::kExtMax) return seed;
  }
}

TEST(Warehouse, SuctionGraspsAnItemWithinReachCarriesItAndReleasesIt) {
  Episode r("Grasp", graspSeedWithinReach());
  r.farForklift();
  EXPECT_TRUE(r.condition(Warehouse::kNearItem)) << "the Grasp set-up starts next to the item";
  EXPECT_FALSE(r.condition(Warehouse::kHaveItem));
  const auto item = r.env.item();
  // Out of reach (0.1 above the top): suction does not attach.
  auto j = armFor(r.env, {item[0], item[1], item[2] + C::kItemSize / 2 + 0.1});
  r.env.setArm(j[0], j[1], j[2]);
  r.step(act(0, 0, 0, 0, 0, true));
  EXPECT_FALSE(r.env.attached());
  // On the top surface: it attaches, the grasp flag is set, Grasp gets its bonus and the set-up ends.
  j = armFor(r.env, {item[0], item[1], item[2] + C::kItemSize / 2 + 0.02});
  r.env.setArm(j[0], j[1], j[2]);
  const StepResult grasped = r.step(act(0, 0, 0, 0, 0, true));
  EXPECT_TRUE(r.env.attached());
  EXPECT_TRUE(r.condition(Warehouse::kHaveItem));
  EXPECT_EQ(r.obs[0], 1.0f);
  EXPECT_GE(r.rewards[Warehouse::kGraspReward], 0.2f);
  EXPECT_TRUE(grasped.terminated && grasped.success);
  // Lifting carries it.
  for (int k = 0; k < 5; ++k) r.step(act(0, 0, 2, 0, 0, true));
  EXPECT_GT(r.env.item()[2], item[2] + 0.1);
  // Turning the arm away and releasing: it falls to the floor.
  for (int k = 0; k < 20; ++k) r.step(act(0, 0, 0, 2, 0, true));
  r.step(act(0, 0));
  EXPECT_FALSE(r.env.attached());
  for (int k = 0; k < 30; ++k) r.step(act(0, 0));
  EXPECT_NEAR(r.env.item()[2], C::kItemSize / 2, 0.03) << "on the floor";
}

TEST(Warehouse, AnItemReleasedOverThePlacingPointIsPlacedAndOneDroppedElsewhereIsPenalised) {
  Episode r("Place", 5);
  r.farForklift();
  EXPECT_TRUE(r.condition(Warehouse::kHaveItem));
  EXPECT_TRUE(r.condition(Warehouse::kAtGoal));
  const Vec2 t = r.env.target();
  // Carry the item (its centre 0.17 below the cup) to 1 cm above the placing point.
  const auto j = armFor(r.env, {t.x, t.y, WarehouseLayout::kTableHeight + C::kItemSize + 0.03});
  ASSERT_LE(j[2], C::kExtMax);
  r.env.setArm(j[0], j[1], j[2]);
  r.step(act(0, 0, 0, 0, 0, true));
  StepResult s = r.step(act(0, 0));  // release
  bool placed = false;
  for (int k = 0; k < 40 && !s.terminated; ++k) s = r.step(act(0, 0));
  placed = s.success;
  EXPECT_TRUE(placed) << "item at " << r.env.item()[0] << ", " << r.env.item()[1] << ", " << r.env.item()[2];
  EXPECT_TRUE(r.condition(Warehouse::kItemPlaced));

  // The same drop with the term scaled away (a training stage's reward_scales:
  // {drop: 0}) earns the same progress without the -0.25.
  float drop_reward[2] = {0, 0};
  for (const double scale : {1.0, 0.0}) {
    Episode d("Place", 5);
    d.env.setRewardScale("drop", scale);
    d.farForklift();
    for (int k = 0; k < 20; ++k) d.step(act(0, 0, 0, 2, 0, true));  // swing the item away from the table
    const StepResult dropped = d.step(act(0, 0));
    EXPECT_TRUE(dropped.terminated);
    EXPECT_FALSE(dropped.success);
    drop_reward[scale == 0] = d.rewards[Warehouse::kPlaceReward];
  }
  EXPECT_LT(drop_reward[0], -0.2f);
  EXPECT_NEAR(drop_reward[0] - drop_reward[1], -0.25f, 1e-4f);
}

TEST(Warehouse, AnItemSetDownOnThePlacingPointIsPlacedByTheReleaseItselfOneDroppedFromAboveOnceItRests) {
  // Place's convergence set is HaveItem or ItemPlaced: a placement that left it
  // for a step at every release would be a violation the estimator has to forbid.
  auto heldOver = [](double above_rest) {
    auto r = std::make_unique<Episode>("Place", 5);
    r->farForklift();
    const Vec2 t = r->env.target();
    // The cup 0.17 above the item's centre; the item's centre rests at table height + half its size.
    const auto j = armFor(r->env, {t.x, t.y, WarehouseLayout::kTableHeight + C::kItemSize + 0.02 + above_rest});
    r->env.setArm(j[0], j[1], j[2]);
    r->step(act(0, 0, 0, 0, 0, true));
    return r;
  };
  {
    auto r = heldOver(0);  // set down, the arm turning slowly (level 1) as it lets go
    const StepResult s = r->step(act(0, 0, 0, 1, 0, false));
    EXPECT_TRUE(s.success && s.terminated);
    EXPECT_TRUE(r->condition(Warehouse::kItemPlaced));
    EXPECT_FALSE(r->condition(Warehouse::kHaveItem));
    EXPECT_GT(r->rewards[Warehouse::kPlaceReward], 0.2f);
  }
  {
    auto r = heldOver(0.15);  // let go from 15 cm: it falls, and is placed once it rests
    StepResult s = r->step(act(0, 0));
    EXPECT_FALSE(r->condition(Warehouse::kItemPlaced) || r->condition(Warehouse::kHaveItem));
    EXPECT_FALSE(s.terminated) << "falling over the placing point is neither placed nor dropped";
    int steps = 0;
    for (; steps < 20 && !s.terminated; ++steps) s = r->step(act(0, 0));
    EXPECT_TRUE(s.success) << "item at z " << r->env.item()[2];
    EXPECT_GE(steps, 1);
  }
  {
    // Pressed down onto the table, the arm stops where the item meets it (the item
    // is kinematic while carried; Bullet alone would let it pass into the table).
    auto r = heldOver(0.12);
    for (int k = 0; k < 12; ++k) r->step(act(0, 0, -1, 0, 0, true));
    EXPECT_NEAR(r->env.item()[2], WarehouseLayout::kTableHeight + C::kItemSize / 2, 0.01) << "on the table top, not in it";
    EXPECT_TRUE(r->env.attached());
    const StepResult s = r->step(act(0, 0, -1, 0, 0, false));  // still pressing: the arm cannot move, so it lets go at rest
    EXPECT_TRUE(s.success) << "set down and released: placed at once";
  }
  {
    auto r = heldOver(0);  // let go at table height while the arm pitches fast (level 2, about 0.9 m/s)
    r->step(act(0, 0, 2, 0, 0, false));
    EXPECT_FALSE(r->condition(Warehouse::kItemPlaced)) << "an item that slides on is not resting";
  }
}

TEST(Warehouse, TheForkliftDrivesItsRouteWithBoundedSpeedsAndPauses) {
  std::mt19937_64 rng(7);
  const auto layout = WarehouseLayout::training();
  Forklift f(layout.forklift_route, rng);
  int paused = 0, moving = 0;
  for (int k = 0; k < 6000; ++k) {
    f.advance(0.1, rng);
    const double speed = std::hypot(f.velocity().x, f.velocity().y);
    EXPECT_LE(speed, Forklift::kMaxSpeed + 1e-6);
    EXPECT_GE(f.legSpeed(), Forklift::kMinSpeed);
    (f.paused() ? paused : moving) += 1;
    // It stays in the aisles: never over a shelf.
    for (const auto& s : layout.shelves) {
      ASSERT_GT(distanceToRectangle(f.position(), {s.x, s.y}, 0, s.size_x / 2, s.size_y / 2), 0.0) << k;
    }
  }
  EXPECT_GT(paused, 50);
  EXPECT_GT(moving, 3000);
}

TEST(Warehouse, SafeFollowsTheForkliftDistanceAndTheTaskStopsWhenItIsLost) {
  Episode r("task");
  r.env.placeBase(15, 9, 0);
  r.env.placeForklift(15 + 3.8 + Forklift::kLength / 2, 9, 0, true);
  r.step(act(0, 0));
  EXPECT_TRUE(r.condition(Warehouse::kSafe)) << "footprint 3.8 away";
  r.env.placeBase(15.2, 9, 0);
  const StepResult s = r.step(act(0, 0));
  EXPECT_FALSE(r.condition(Warehouse::kSafe)) << "footprint 3.6 away";
  EXPECT_TRUE(s.terminated) << "an emergency stop";
  EXPECT_FALSE(s.success);
  // Driving into it is a collision, penalised in Move.
  Episode c("MoveToItem");
  c.env.placeBase(15, 9, 0);
  c.env.placeForklift(15 + 0.3 + Forklift::kLength / 2 + 0.1, 9, 0, true);
  bool hit = false;
  for (int k = 0; k < 10 && !hit; ++k) {
    c.step(act(2, 2));
    hit = c.env.hitForklift();
  }
  EXPECT_TRUE(hit);
  EXPECT_LE(c.rewards[Warehouse::kMoveReward], -0.3f);
}

TEST(Warehouse, NearItemAndAtGoalUseTheirThresholds) {
  Episode r("task");
  r.farForklift();
  const Vec2 t = r.env.target();
  const double side = t.x < 15 ? 1 : -1;
  r.env.placeBase(t.x + side * (WarehouseLayout::kTableSize / 2 + 1.4), t.y, 0);
  r.step(act(0, 0));
  EXPECT_TRUE(r.condition(Warehouse::kAtGoal));
  r.env.placeBase(t.x + side * (WarehouseLayout::kTableSize / 2 + 1.6), t.y, 0);
  r.step(act(0, 0));
  EXPECT_FALSE(r.condition(Warehouse::kAtGoal));
  const auto item = r.env.item();
  r.env.placeBase(item[0] + 1.9, item[1], kPi);
  r.env.setArm(0, 0, C::kExtMin);  // the cup 1.7 from the item horizontally
  r.step(act(0, 0));
  const auto ee = r.env.endEffector();
  const double d = std::sqrt(std::pow(ee[0] - item[0], 2) + std::pow(ee[1] - item[1], 2) + std::pow(ee[2] - item[2], 2));
  EXPECT_EQ(r.condition(Warehouse::kNearItem), d <= 1.95) << d;
  r.env.setArm(0, 0, 1.0);
  r.step(act(0, 0));
  EXPECT_TRUE(r.condition(Warehouse::kNearItem));
}

TEST(Warehouse, ASeededRolloutIsDeterministic) {
  auto rollout = [](std::uint64_t seed, int warmup) {
    Warehouse env;
    std::vector<float> obs(37), rewards(4);
    env.setSetup("task");
    if (warmup) {  // another episode before: nothing may carry over
      env.reset(99, obs);
      for (int k = 0; k < warmup; ++k) env.step((k * 977) % 6250, obs, rewards);
    }
    env.reset(seed, obs);
    std::uint64_t h = 1469598103934665603ULL, lcg = 12345;
    for (int k = 0; k < 300; ++k) {
      lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
      const StepResult r = env.step(static_cast<int>(lcg >> 33) % 6250, obs, rewards);
      for (const float x : obs) h = (h ^ std::hash<float>{}(x)) * 1099511628211ULL;
      for (const float x : rewards) h = (h ^ std::hash<float>{}(x)) * 1099511628211ULL;
      if (r.terminated) env.reset(seed + static_cast<std::uint64_t>(k), obs);
    }
    return h;
  };
  EXPECT_EQ(rollout(4, 0), rollout(4, 0));
  EXPECT_EQ(rollout(4, 0), rollout(4, 57));
  EXPECT_NE(rollout(4, 0), rollout(5, 0));
}

TEST(Warehouse, TheEvaluationLayoutIsNotTheTrainingLayout) {
  const auto train = WarehouseLayout::training(), eval = WarehouseLayout::evaluation();
  EXPECT_EQ(train.shelves.size(), eval.shelves.size());
  EXPECT_NEAR(eval.shelves[1].y - train.shelves[1].y, 2.0, 1e-9) << "the second column shifted by +2";
  EXPECT_NEAR(eval.shelves[0].y, train.shelves[0].y, 1e-9);
  EXPECT_GT(eval.pick_tables[0].x, 15) << "pick and delivery sides swapped";
  EXPECT_NEAR(eval.forklift_route[0].y, WarehouseLayout::kFloorY - train.forklift_route[0].y, 1e-9) << "mirrored in y";
  Episode r("task_eval");
  EXPECT_GT(r.env.item()[0], 15) << "the item starts on the right";
  EXPECT_THROW(r.env.setSetup("bogus"), std::invalid_argument);
}

TEST(Warehouse, GraspAndPlaceStartInTheirRegionsHalfAtTheTableHalfWhereMoveHandsOver) {
  int grasp_reach = 0, place_reach = 0, place_at_edge = 0, place_table_behind = 0, place_item_beside = 0, grasp_item_behind = 0,
      grasp_at_edge = 0;
  const int n = 200;
  for (std::uint64_t seed = 0; seed < n; ++seed) {
    Episode g("Grasp", seed);
    EXPECT_TRUE(g.condition(Warehouse::kNearItem) && !g.condition(Warehouse::kHaveItem)) << "Grasp seed " << seed;
    EXPECT_TRUE(g.condition(Warehouse::kSafe)) << "Grasp seed " << seed;
    const auto item = g.env.item();
    const auto j = armFor(g.env, {item[0], item[1], item[2] + C::kItemSize / 2 + 0.02});
    grasp_reach += j[2] <= C::kExtMax && std::abs(j[1]) <= C::kPitchMax;
    Episode p("Place", seed);
    EXPECT_TRUE(p.condition(Warehouse::kAtGoal) && p.condition(Warehouse::kHaveItem)) << "Place seed " << seed;
    const Vec2 t = p.env.target();
    // The cup above the placing point with the item (held 0.17 below it) just over the table.
    place_reach += armFor(p.env, {t.x, t.y, WarehouseLayout::kTableHeight + C::kItemSize + 0.03})[2] <= C::kExtMax;
    const double half = WarehouseLayout::kTableSize / 2;
    const auto b = p.env.base();
    place_at_edge += distanceToRectangle({b.x, b.y}, t, 0, half, half) >= C::kAtGoal - 0.15;
    place_table_behind += std::cos(std::atan2(t.y - b.y, t.x - b.x) - b.yaw) < 0;
    const auto cup = p.env.endEffector(), held = p.env.item();
    place_item_beside += held[2] > cup[2] - C::kItemSize / 2;  // not hanging below the cup
    EXPECT_EQ(p.env.carriedItemPenetration(), 0.0) << "Place seed " << seed;
    const auto gb = g.env.base();
    grasp_item_behind += std::cos(std::atan2(item[1] - gb.y, item[0] - gb.x) - gb.yaw) < 0;
    const auto cup_g = g.env.endEffector();
    grasp_at_edge += std::hypot(item[0] - cup_g[0], item[1] - cup_g[1], item[2] - cup_g[2]) >= C::kNearItem - 0.15;
  }
  // As Move hands over under the tree: a quarter of the Place starts at AtGoal's
  // edge, and Move may back in (the table or the item behind the base); Grasp may
  // have attached the item by a side.
  EXPECT_GT(place_at_edge, n * 15 / 100);
  EXPECT_LT(place_at_edge, n * 35 / 100);
  EXPECT_GT(place_table_behind, n * 15 / 100);
  EXPECT_LT(place_table_behind, n * 35 / 100);
  EXPECT_GT(grasp_item_behind, n * 15 / 100);
  EXPECT_LT(grasp_item_behind, n * 35 / 100);
  // Move reaches the item the step the cup comes within NearItem's 1.95: a quarter
  // of the Grasp starts have the cup within 0.15 of that edge.
  EXPECT_GT(grasp_at_edge, n * 15 / 100);
  EXPECT_LT(grasp_at_edge, n * 35 / 100);
  EXPECT_GT(place_item_beside, n * 25 / 100);
  EXPECT_LT(place_item_beside, n * 50 / 100);
  // The starts at the table are within reach (about half); the handed-over ones mostly not.
  EXPECT_GT(grasp_reach, n * 4 / 10);
  EXPECT_LT(grasp_reach, n * 9 / 10);
  EXPECT_GT(place_reach, n * 4 / 10);
  EXPECT_LT(place_reach, n * 8 / 10);
}

TEST(Warehouse, MovesDistanceIsTheFreePathAroundShelvesNotTheStraightLine) {
  const auto& fields = MoveFields::training();
  const WarehouseLayout layout = WarehouseLayout::training();
  const Vec2 table = layout.pick_tables[1];  // (2, 9)
  const DistanceField& to_table = fields.towards(table, false);
  const double half = WarehouseLayout::kTableSize / 2;
  auto straight = [&](Vec2 p) { return distanceToRectangle(p, table, 0, half, half); };
  // Near the table, with nothing in between, it is the straight line.
  EXPECT_NEAR(to_table({3.5, 9.0}), straight({3.5, 9.0}), 0.02);
  EXPECT_NEAR(to_table({2.0, 10.2}), straight({2.0, 10.2}), 0.02);
  // Behind the middle shelf of the first column (x 5..13 at y = 9): the straight
  // line runs through it; the free path goes round its end at x = 5, keeping
  // the clearance: from (9, 9.9) west along the aisle to (4.65, 9.85), then to the table.
  const Vec2 behind{9.0, 9.9};
  const double around = std::hypot(9.0 - 4.65, 0.05) + straight({4.65, 9.85});
  EXPECT_GT(to_table(behind), straight(behind) + 0.05);
  EXPECT_NEAR(to_table(behind), around, 0.15);
  // Along a free aisle it falls by the distance driven (8-connected grid: within 8%).
  const double a = to_table({20.0, 6.75}), b = to_table({18.0, 6.75});
  EXPECT_NEAR(a - b, 2.0, 0.16);
  // Pressed against a shelf (inside the clearance), a finite distance no smaller
  // than that of the free aisle next to it.
  const Vec2 against{9.0, 9.55};
  EXPECT_FALSE(to_table.free(against));
  EXPECT_TRUE(std::isfinite(to_table(against)));
  EXPECT_GE(to_table(against) + 1e-9, to_table({9.0, 9.9}) - 0.36);
  // The Move to goal fields measure to AtGoal's region: 0 within 1.5 of the table.
  const Vec2 delivery = layout.delivery_tables[0];
  EXPECT_NEAR(fields.towards(delivery, true)({delivery.x - half - 1.0, delivery.y}), 0.0, 1e-9);
  EXPECT_NEAR(fields.towards(delivery, true)({delivery.x - half - 2.5, delivery.y}), 1.0, 0.02);
}

TEST(Warehouse, AForkliftZoneCostLeadsMovesDistanceRoundTheForkliftsReach) {
  const WarehouseLayout layout = WarehouseLayout::training();
  constexpr double kCost = 9;                                                     // a metre in the zone counts 10
  const Vec2 pick = layout.pick_tables[1], delivery = layout.delivery_tables[1];  // (2, 9), (28, 9)
  const DistanceField& plain = MoveFields::training().towards(delivery, true);
  const DistanceField& zoned = MoveFields::training(kCost).towards(delivery, true);
  EXPECT_EQ(&MoveFields::training(kCost), &MoveFields::training(kCost)) << "made once per zone cost";
  // The zone: within 5.3 of the route's legs (x = 15 from y 6.75 to 11.25, and
  // into the first column's middle aisles to x = 9.5).
  EXPECT_TRUE(inForkliftZone(layout, {12.0, 6.75}));
  EXPECT_TRUE(inForkliftZone(layout, {15.0, 2.0}));
  EXPECT_FALSE(inForkliftZone(layout, {15.0, 1.0}));
  EXPECT_FALSE(inForkliftZone(layout, {15.0, 17.0}));
  EXPECT_DOUBLE_EQ(distanceToRoute(layout, {12.0, 6.75}), 0.0);   // on a leg
  EXPECT_DOUBLE_EQ(distanceToRoute(layout, {15.0, 2.0}), 4.75);   // below the cross-aisle's leg
  EXPECT_DOUBLE_EQ(distanceToRoute(layout, {5.0, 11.25}), 4.5);   // beyond a leg's end at x = 9.5
  EXPECT_DOUBLE_EQ(distanceToRoute(layout, {18.0, 15.25}), 5.0);  // from the corner (15, 11.25)
  EXPECT_FALSE(inForkliftZone(layout, {3.0, 9.0}));
  EXPECT_FALSE(inForkliftZone(layout, {21.0, 9.0}));
  // Where no path to the goal enters the zone, nothing changes.
  EXPECT_NEAR(zoned({25.5, 9.5}), plain({25.5, 9.5}), 1e-9);
  // Any path out of the zone runs at least its distance to the zone's edge in it,
  // each metre costing kCost more: from (12, 6.75), on a leg, that is 5.3 m
  // (less a few grid cells of slack).
  EXPECT_GE(zoned({12.0, 6.75}), plain({12.0, 6.75}) + kCost * 5.0);
  // From the pick area the cheapest way skirts the zone along a wall: longer
  // than the plain free path through the middle aisle, and by less than its
  // cost through the zone would be.
  const Vec2 start{pick.x + 1.5, pick.y};
  EXPECT_GT(zoned(start), plain(start) + 5.0);
  const Vec2 corridor{15.0, 1.0};  // below the zone, halfway
  EXPECT_LT(zoned(start), plain(start) + kCost * 10.0);
  EXPECT_NEAR(zoned(corridor), plain(corridor), 0.6) << "the corridor along the wall is outside the zone all the way";
  // The Move reward's term: a cost per metre, 0 the plain path; checked like the others.
  Episode r("MoveToGoal", 4);
  EXPECT_THROW(r.env.setRewardScale("forklift_zone", -1), std::invalid_argument);
  EXPECT_NO_THROW(r.env.setRewardScale("forklift_zone", kCost));
  EXPECT_THROW(DistanceField(layout, delivery, 1.5, std::nan("")), std::invalid_argument);
}

TEST(Warehouse, MovesSetUpsEndAtTheirGoalWithTheArrivalBonusOrAtTheEmergencyStop) {
  // Move to item: the item coming within reach ends the set-up (the tree hands
  // over to Grasp there) and is the arrival, worth +0.5.
  Episode r("MoveToItem", 2);
  r.farForklift();
  const auto item = r.env.item();
  r.env.placeBase(item[0] + 2.4, item[1], 3.14159);  // facing the item, just out of reach
  r.env.setArm(0, 0, C::kExtMin);
  ASSERT_FALSE(r.condition(Warehouse::kNearItem));
  StepResult s;
  float arrival = 0;
  for (int k = 0; k < 20 && !s.terminated; ++k) {
    s = r.step(act(1, 1));
    arrival = r.rewards[Warehouse::kMoveReward];
  }
  EXPECT_TRUE(s.terminated && s.success);
  EXPECT_TRUE(r.condition(Warehouse::kNearItem));
  EXPECT_GT(arrival, 0.45f);
  // Dropping the item in Move to goal ends the set-up, and is no arrival at the
  // item (the item is then within reach) nor progress (the target changes).
  Episode d("MoveToGoal", 3);
  d.farForklift();
  const StepResult drop = d.step(act(0, 0));  // suction off
  EXPECT_FALSE(d.condition(Warehouse::kHaveItem));
  EXPECT_TRUE(d.condition(Warehouse::kNearItem));
  EXPECT_TRUE(drop.terminated && !drop.success);
  EXPECT_LT(std::abs(d.rewards[Warehouse::kMoveReward]), 0.01f);
  // The forklift coming within 3.7 m is the emergency stop: the set-up ends, not a success.
  Episode f("MoveToGoal", 4);
  f.env.placeBase(15, 9, 0);
  f.env.placeForklift(15, 9 + 0.6 + 3.5, 0, true);
  const StepResult stop = f.step(act(0, 0));
  EXPECT_FALSE(f.condition(Warehouse::kSafe));
  EXPECT_TRUE(stop.terminated);
  EXPECT_FALSE(stop.success);
}

TEST(Warehouse, AnItemCarriedFromTheStartIsClearOfTheTablesWithTheArmAsTheNodeBeforeLeavesIt) {
  // Move to goal starts with the arm above the tables; half the Place starts hold it
  // anywhere in its ranges (under the tree Move arrived with it turned backwards or
  // low), the item clear.
  for (const char* setup : {"MoveToGoal", "Place"}) {
    const bool place = std::string(setup) == "Place";
    int above = 0, turned_back = 0;
    for (std::uint64_t seed = 0; seed < 100; ++seed) {
      Episode r(setup, seed);
      ASSERT_TRUE(r.env.attached());
      ASSERT_EQ(r.env.carriedItemPenetration(), 0.0) << setup << " seed " << seed;
      const auto arm = r.env.armJoints();
      if (arm == std::array<double, 3>{0, 0.8, 0.6}) {
        ++above;
        ASSERT_GT(r.env.item()[2] - C::kItemSize / 2, WarehouseLayout::kTableHeight) << setup << " seed " << seed;
      } else if (std::abs(arm[0]) > kPi / 2) {
        ++turned_back;
      }
    }
    if (place) {
      EXPECT_GT(above, 30);
      EXPECT_LT(above, 90);
      EXPECT_GT(turned_back, 5);
    } else {
      EXPECT_EQ(above, 100) << "every Move to goal start holds the arm above the tables";
    }
  }
  // Half the MoveToGoal starts are where Grasp hands over: next to a pick table.
  int at_pick_table = 0;
  for (std::uint64_t seed = 0; seed < 100; ++seed) {
    Episode r("MoveToGoal", seed);
    for (const auto& t : r.env.layout().pick_tables) {
      if (std::hypot(r.env.base().x - t.x, r.env.base().y - t.y) < 1.2) ++at_pick_table;
    }
  }
  EXPECT_GT(at_pick_table, 30);
  EXPECT_LT(at_pick_table, 70);
}

TEST(Warehouse, GraspAndPlaceStartsAreClearOfTheTableSoTheBaseStaysWhereItStarts) {
  // A start that touched the table was pushed and turned by the solver with the
  // wheels still (a Place release then moved the item and was no placement).
  for (const char* setup : {"Grasp", "Place"}) {
    for (std::uint64_t seed = 0; seed < 100; ++seed) {
      Episode r(setup, seed);
      r.farForklift();
      const auto before = r.env.base();
      r.step(act(0, 0, 0, 0, 0, std::string(setup) == "Place"));
      const auto after = r.env.base();
      ASSERT_NEAR(after.x, before.x, 1e-4) << setup << " seed " << seed;
      ASSERT_NEAR(after.y, before.y, 1e-4) << setup << " seed " << seed;
      ASSERT_NEAR(after.yaw, before.yaw, 1e-4) << setup << " seed " << seed;
    }
  }
}

TEST(Warehouse, TrainingDrawsWhichSideThePickTablesAreOnTheEvaluationLayoutDoesNot) {
  int east = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    Episode r("MoveToItem", seed);
    const auto item = r.env.item();
    const bool item_east = item[0] > 15;
    east += item_east;
    // The item is on a pick table of this episode's layout, and the target across the floor.
    EXPECT_EQ(r.env.target().x < 15, item_east) << "seed " << seed;
    double nearest = 1e9;
    for (const Vec2 t : r.env.layout().pick_tables) nearest = std::min(nearest, std::hypot(item[0] - t.x, item[1] - t.y));
    EXPECT_LT(nearest, 0.5) << "seed " << seed;
  }
  EXPECT_GT(east, 70);
  EXPECT_LT(east, 130);
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    Episode e("task_eval", seed);
    EXPECT_GT(e.env.item()[0], 15) << "the evaluation layout's pick tables are on the east side, always";
  }
}
