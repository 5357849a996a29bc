#pragma once
// The forklift: a kinematic box that drives a closed route of waypoints with a
// speed drawn per leg from [0.8, 2.0] m/s and pauses of 0-3 s at random
// waypoints. The agent sees only its pose and velocity, never the route.

#include <random>
#include <vector>

#include "cbtrl/envs/warehouse_layout.h"

namespace cbtrl::envs {

class Forklift {
 public:
  static constexpr double kLength = 2.5, kWidth = 1.2, kHeight = 2.0;
  static constexpr double kMinSpeed = 0.8, kMaxSpeed = 2.0, kMaxPause = 3.0;
  static constexpr double kPauseProbability = 0.5;  ///< of pausing at a waypoint (ours)

  /// Starts at a random waypoint of the route, heading to the next one.
  Forklift(std::vector<Vec2> route, std::mt19937_64& rng);
  /// Advances by dt seconds.
  void advance(double dt, std::mt19937_64& rng);

  /// Moves it (tests); it drives on from there towards its next waypoint.
  void teleport(Vec2 p, double yaw);

  Vec2 position() const { return position_; }
  double yaw() const { return yaw_; }
  Vec2 velocity() const { return velocity_; }
  double yawRate() const { return yaw_rate_; }
  double legSpeed() const { return speed_; }
  bool paused() const { return pause_left_ > 0; }
  /// Distance from a point to its footprint (0 inside).
  double distanceTo(Vec2 p) const;

 private:
  void startLeg(std::mt19937_64& rng);
  std::vector<Vec2> route_;
  std::size_t next_ = 0;  // the waypoint it drives to
  Vec2 position_;
  double yaw_ = 0, speed_ = 1, pause_left_ = 0;
  Vec2 velocity_;
  double yaw_rate_ = 0;
};

}  // namespace cbtrl::envs
