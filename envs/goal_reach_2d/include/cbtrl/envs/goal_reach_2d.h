#pragma once
// goal-reach-2d (../shared/specs/goal-reach-2d.md), number for number, on Box2D.
// A point mass in a 20 x 10 m arena reaches the goal disc G around (10, 9); the
// lava U (x in [10, 18], y in [3, 7]) is unsafe, and the slope L (x in [2, 10),
// y in [3, 7]) carries the agent at +x into U.

#include <memory>
#include <random>

#include "cbtrl/envs/environment.h"

namespace cbtrl::envs {

/// The task's fixed numbers (metres, seconds).
struct GoalReach2dConstants {
  static constexpr double kWidth = 20.0, kHeight = 10.0;
  static constexpr double kDt = 0.2;
  static constexpr double kMaxSpeed = 1.5;
  static constexpr double kSlopeVx = 2.0, kSlopeVy = 0.0;  // clipped to 1.5 afterwards
  static constexpr double kUnsafeX0 = 10, kUnsafeX1 = 18, kUnsafeY0 = 3, kUnsafeY1 = 7;
  static constexpr double kSlopeX0 = 2, kSlopeX1 = 10, kSlopeY0 = 3, kSlopeY1 = 7;
  static constexpr double kGoalX = 10, kGoalY = 9, kGoalRadius = 1;
  static constexpr int kActions = 25;
  static constexpr int kMaxSteps = 200;
  static constexpr double kGoalRewardScale = 13.0;

  static bool inUnsafe(double x, double y) { return x >= kUnsafeX0 && x <= kUnsafeX1 && y >= kUnsafeY0 && y <= kUnsafeY1; }
  static bool onSlope(double x, double y) { return x >= kSlopeX0 && x < kSlopeX1 && y >= kSlopeY0 && y <= kSlopeY1; }
  static double goalDistance(double x, double y);
  static bool atGoal(double x, double y) { return goalDistance(x, y) <= kGoalRadius; }
  /// Acceleration of action a: (a / 5 - 2, a % 5 - 2) m/s^2, the base-5 digits (the integer division is meant).
  static double accelX(int a) { return a / 5 - 2; }  // NOLINT(bugprone-integer-division)
  static double accelY(int a) { return a % 5 - 2; }
};

class GoalReach2d final : public Environment {
 public:
  /// Condition bits, in spec().conditions order.
  enum Condition : int { kSafe = 0, kAtGoal = 1 };
  /// Reward channels, in spec().reward_channels order.
  enum Reward : int { kSafetyReward = 0, kGoalReward = 1, kStandardReward = 2 };

  GoalReach2d();
  ~GoalReach2d() override;

  const EnvSpec& spec() const override { return spec_; }
  void setSetup(const std::string& setup) override;
  void reset(std::uint64_t seed, std::span<float> observation) override;
  StepResult step(int action, std::span<float> observation, std::span<float> rewards) override;
  bt::Valuation conditions() const override;
  void logState(std::span<double> values) const override;
  int elapsedSteps() const override { return steps_; }

  /// Places the agent (for tests and plots); the episode's step count restarts.
  void setState(double x, double y, double vx, double vy);
  double x() const { return x_; }
  double y() const { return y_; }
  double vx() const { return vx_; }
  double vy() const { return vy_; }

 private:
  struct Physics;
  void observe(std::span<float> observation) const;

  EnvSpec spec_;
  std::unique_ptr<Physics> physics_;
  bool safety_setup_ = false;
  double x_ = 0, y_ = 0, vx_ = 0, vy_ = 0;
  int steps_ = 0;
};

}  // namespace cbtrl::envs
