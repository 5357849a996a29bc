#include "cbtrl/envs/goal_reach_2d.h"

#include <box2d/box2d.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cbtrl::envs {

using C = GoalReach2dConstants;

double GoalReach2dConstants::goalDistance(double x, double y) { return std::hypot(x - kGoalX, y - kGoalY); }

// Box2D carries the motion: a zero-gravity, frictionless circle whose velocity is
// set each step, inside four static walls placed so that its centre is confined to
// the arena. The spec's wall rule (clamp, zero that velocity component) is then
// applied exactly, because Box2D would zero the normal velocity one step late.
struct GoalReach2d::Physics {
  static constexpr float kRadius = 0.01f;
  b2World world{b2Vec2(0.0f, 0.0f)};
  b2Body* agent = nullptr;

  Physics() {
    b2BodyDef walls_def;
    b2Body* walls = world.CreateBody(&walls_def);
    const float w = static_cast<float>(C::kWidth), h = static_cast<float>(C::kHeight), t = 1.0f;
    auto wall = [&](float cx, float cy, float hx, float hy) {
      b2PolygonShape box;
      box.SetAsBox(hx, hy, b2Vec2(cx, cy), 0.0f);
      b2FixtureDef f;
      f.shape = &box;
      f.friction = 0.0f;
      walls->CreateFixture(&f);
    };
    wall(-kRadius - t, h / 2, t, h / 2 + 2 * t);
    wall(w + kRadius + t, h / 2, t, h / 2 + 2 * t);
    wall(w / 2, -kRadius - t, w / 2 + 2 * t, t);
    wall(w / 2, h + kRadius + t, w / 2 + 2 * t, t);

    b2BodyDef def;
    def.type = b2_dynamicBody;
    def.fixedRotation = true;
    def.linearDamping = 0.0f;
    def.bullet = true;
    agent = world.CreateBody(&def);
    b2CircleShape circle;
    circle.m_radius = kRadius;
    b2FixtureDef f;
    f.shape = &circle;
    f.density = 1.0f;
    f.friction = 0.0f;
    f.restitution = 0.0f;
    agent->CreateFixture(&f);
  }
};

GoalReach2d::GoalReach2d() : physics_(std::make_unique<Physics>()) {
  spec_.name = "goal_reach_2d";
  spec_.observation_names = {"x", "y", "vx", "vy"};
  spec_.observation_offset = {10.0f, 5.0f, 0.0f, 0.0f};
  spec_.observation_scale = {10.0f, 5.0f, 1.5f, 1.5f};
  spec_.actions = C::kActions;
  spec_.action_decoding = "acceleration (a / 5 - 2, a % 5 - 2) m/s^2, integer division; a = 12 is zero";
  spec_.action_factors = {5, 5};  // a % 5 (y) fastest, then a / 5 (x)
  spec_.conditions = {"Safe", "AtGoal"};
  spec_.reward_channels = {"Safety", "Goal", "Standard"};
  spec_.setups = {"task", "Safety"};
  spec_.max_episode_steps = C::kMaxSteps;
  spec_.state_columns = {"x", "y", "vx", "vy"};
}

GoalReach2d::~GoalReach2d() = default;

void GoalReach2d::setSetup(const std::string& setup) {
  if (setup == "task") {
    safety_setup_ = false;
  } else if (setup == "Safety") {
    safety_setup_ = true;
  } else {
    throw std::invalid_argument("goal_reach_2d: unknown set-up '" + setup + "' (task, Safety)");
  }
}

void GoalReach2d::reset(std::uint64_t seed, std::span<float> observation) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  double x, y;
  if (safety_setup_) {  // the Safety controller's dedicated set-up: anywhere in L and U
    x = uniform(C::kSlopeX0, C::kUnsafeX1);
    y = uniform(C::kSlopeY0, C::kSlopeY1);
  } else {  // mu
    x = 10.0 + uniform(-8.0, 8.0);
    y = 1.0;
  }
  const double vx = uniform(-C::kMaxSpeed, C::kMaxSpeed);
  const double vy = uniform(-C::kMaxSpeed, C::kMaxSpeed);
  setState(x, y, vx, vy);
  observe(observation);
}

void GoalReach2d::setState(double x, double y, double vx, double vy) {
  x_ = x, y_ = y, vx_ = vx, vy_ = vy;
  steps_ = 0;
  physics_->agent->SetTransform(b2Vec2(static_cast<float>(x), static_cast<float>(y)), 0.0f);
  physics_->agent->SetLinearVelocity(b2Vec2(static_cast<float>(vx), static_cast<float>(vy)));
}

StepResult GoalReach2d::step(int action, std::span<float> observation, std::span<float> rewards) {
  if (action < 0 || action >= C::kActions) {
    throw std::invalid_argument("goal_reach_2d: action " + std::to_string(action) + " is outside [0, 25)");
  }
  if (rewards.size() != spec_.reward_channels.size() || observation.size() != spec_.observation_names.size()) {
    throw std::invalid_argument("goal_reach_2d: observation or reward buffer has the wrong size");
  }
  // 1. accelerate; 2. the slope overrides (position before the step); 3. clip.
  double vx = vx_ + C::accelX(action) * C::kDt;
  double vy = vy_ + C::accelY(action) * C::kDt;
  if (C::onSlope(x_, y_)) {
    vx = C::kSlopeVx;
    vy = C::kSlopeVy;
  }
  vx = std::clamp(vx, -C::kMaxSpeed, C::kMaxSpeed);
  vy = std::clamp(vy, -C::kMaxSpeed, C::kMaxSpeed);

  // 4. move (Box2D), then the wall rule per axis.
  b2Body* body = physics_->agent;
  body->SetLinearVelocity(b2Vec2(static_cast<float>(vx), static_cast<float>(vy)));
  physics_->world.Step(static_cast<float>(C::kDt), 8, 3);
  const b2Vec2 p = body->GetPosition();
  double x = p.x, y = p.y;
  const double free_x = x_ + vx * C::kDt, free_y = y_ + vy * C::kDt;
  if (free_x <= 0.0 || free_x >= C::kWidth) {
    x = std::clamp(free_x, 0.0, C::kWidth);
    vx = 0.0;
  }
  if (free_y <= 0.0 || free_y >= C::kHeight) {
    y = std::clamp(free_y, 0.0, C::kHeight);
    vy = 0.0;
  }
  x_ = x, y_ = y, vx_ = vx, vy_ = vy;
  body->SetTransform(b2Vec2(static_cast<float>(x), static_cast<float>(y)), 0.0f);
  body->SetLinearVelocity(b2Vec2(static_cast<float>(vx), static_cast<float>(vy)));
  ++steps_;

  const bool unsafe = C::inUnsafe(x_, y_);
  const bool at_goal = C::atGoal(x_, y_);
  rewards[kSafetyReward] = unsafe ? -1.0f : 0.0f;
  rewards[kGoalReward] = static_cast<float>(-C::goalDistance(x_, y_) / C::kGoalRewardScale);
  rewards[kStandardReward] = -((unsafe ? 1.0f : 0.0f) + (at_goal ? 0.0f : 1.0f));
  observe(observation);
  StepResult r;
  r.terminated = at_goal;
  r.success = at_goal;
  r.truncated = !at_goal && steps_ >= C::kMaxSteps;
  return r;
}

bt::Valuation GoalReach2d::conditions() const {
  bt::Valuation v = 0;
  if (!C::inUnsafe(x_, y_)) v |= bt::Valuation{1} << kSafe;
  if (C::atGoal(x_, y_)) v |= bt::Valuation{1} << kAtGoal;
  return v;
}

void GoalReach2d::observe(std::span<float> observation) const {
  observation[0] = static_cast<float>(x_);
  observation[1] = static_cast<float>(y_);
  observation[2] = static_cast<float>(vx_);
  observation[3] = static_cast<float>(vy_);
}

void GoalReach2d::logState(std::span<double> values) const {
  values[0] = x_;
  values[1] = y_;
  values[2] = vx_;
  values[3] = vy_;
}

}  // namespace cbtrl::envs
