#pragma once
// A new environment, defined in the tests and nowhere in the project: a walk on a
// line from 0 to 5 (action 0, 1, 2: a step back, none, forward), AtGoal at 5.
// The registries' tests add it (and a toy algorithm) as a newcomer would.

#include <algorithm>
#include <span>
#include <stdexcept>
#include <string>

#include "cbtrl/envs/environment.h"

namespace cbtrl::test {

class LineWalk final : public envs::Environment {
 public:
  LineWalk() {
    spec_.name = "line_walk";
    spec_.observation_names = {"x"};
    spec_.observation_offset = {0};
    spec_.observation_scale = {5};
    spec_.actions = 3;
    spec_.conditions = {"AtGoal"};
    spec_.reward_channels = {"Walk", "Standard"};
    spec_.setups = {"task"};
    spec_.max_episode_steps = 30;
  }
  const envs::EnvSpec& spec() const override { return spec_; }
  void setSetup(const std::string&) override {}
  void reset(std::uint64_t, std::span<float> observation) override {
    x_ = 0, steps_ = 0;
    observation[0] = static_cast<float>(x_);
  }
  envs::StepResult step(int action, std::span<float> observation, std::span<float> rewards) override {
    if (action < 0 || action >= 3) throw std::out_of_range("line_walk: action " + std::to_string(action));
    x_ = std::max(0, x_ + action - 1);
    ++steps_;
    observation[0] = static_cast<float>(x_);
    rewards[0] = rewards[1] = x_ >= 5 ? 1.0f : -0.01f;
    envs::StepResult r;
    r.terminated = r.success = x_ >= 5;
    r.truncated = !r.terminated && steps_ >= spec_.max_episode_steps;
    return r;
  }
  bt::Valuation conditions() const override { return x_ >= 5 ? 1 : 0; }
  void logState(std::span<double>) const override {}
  int elapsedSteps() const override { return steps_; }

 private:
  envs::EnvSpec spec_;
  int x_ = 0, steps_ = 0;
};

/// Its tree: one action that succeeds at AtGoal.
inline const char* kLineWalkTree = R"(<root BTCPP_format="4" main_tree_to_execute="Walk">
  <BehaviorTree ID="Walk"><Action ID="Walk" _successIf="AtGoal"/></BehaviorTree>
  <TreeNodesModel><Condition ID="AtGoal"/><Action ID="Walk"/></TreeNodesModel>
</root>
)";

}  // namespace cbtrl::test
