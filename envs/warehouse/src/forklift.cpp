#include "cbtrl/envs/forklift.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace cbtrl::envs {

Forklift::Forklift(std::vector<Vec2> route, std::mt19937_64& rng) : route_(std::move(route)) {
  if (route_.size() < 2) throw std::invalid_argument("Forklift: a route needs at least two waypoints");
  const std::size_t start = std::uniform_int_distribution<std::size_t>(0, route_.size() - 1)(rng);
  position_ = route_[start];
  next_ = (start + 1) % route_.size();
  yaw_ = std::atan2(route_[next_].y - position_.y, route_[next_].x - position_.x);
  startLeg(rng);
}

void Forklift::startLeg(std::mt19937_64& rng) { speed_ = std::uniform_real_distribution<double>(kMinSpeed, kMaxSpeed)(rng); }

void Forklift::advance(double dt, std::mt19937_64& rng) {
  const Vec2 before = position_;
  const double yaw_before = yaw_;
  double left = dt;
  while (left > 1e-12) {
    if (pause_left_ > 0) {
      const double p = std::min(pause_left_, left);
      pause_left_ -= p;
      left -= p;
      continue;
    }
    const Vec2 target = route_[next_];
    const double dx = target.x - position_.x, dy = target.y - position_.y, d = std::hypot(dx, dy);
    if (d > 1e-9) yaw_ = std::atan2(dy, dx);
    const double step = speed_ * left;
    if (step < d) {
      position_ = {position_.x + dx / d * step, position_.y + dy / d * step};
      left = 0;
    } else {
      position_ = target;
      left -= d / speed_;
      next_ = (next_ + 1) % route_.size();
      startLeg(rng);
      if (std::uniform_real_distribution<double>(0, 1)(rng) < kPauseProbability) {
        pause_left_ = std::uniform_real_distribution<double>(0, kMaxPause)(rng);
      }
    }
  }
  velocity_ = {(position_.x - before.x) / dt, (position_.y - before.y) / dt};
  double dyaw = yaw_ - yaw_before;
  while (dyaw > std::numbers::pi) dyaw -= 2 * std::numbers::pi;
  while (dyaw < -std::numbers::pi) dyaw += 2 * std::numbers::pi;
  yaw_rate_ = dyaw / dt;
}

void Forklift::teleport(Vec2 p, double yaw) {
  position_ = p;
  yaw_ = yaw;
  velocity_ = {0, 0};
  yaw_rate_ = 0;
}

double Forklift::distanceTo(Vec2 p) const { return distanceToRectangle(p, position_, yaw_, kLength / 2, kWidth / 2); }

}  // namespace cbtrl::envs
