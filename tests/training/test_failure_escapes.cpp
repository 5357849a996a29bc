// The escape check: which failures short open-loop programs could have avoided k
// steps before, in an environment where the answer is known.
#include <gtest/gtest.h>

#include "cbtrl/rl/policy.h"
#include "cbtrl/training/failure_escapes.h"

using namespace cbtrl;

namespace {

// A corridor: x starts at 0; factor 0 of the action moves by -1, 0 or +1, factor 1
// does nothing, factor 2 holds a load (1) or lets it fall (0: a failure, as the
// warehouse's item dropped in Move to goal). From x >= 8 a slope carries the
// walker +1 a step whatever it does; reaching x = 10 is a failure. So walking on
// from x = 0 with the load fails at step 9 (the tenth), and an escape exists from
// every state before x = 8, if it keeps holding.
class Corridor final : public envs::Environment {
 public:
  Corridor() {
    spec_.name = "corridor";
    spec_.observation_names = {"x"};
    spec_.observation_offset = {0};
    spec_.observation_scale = {1};
    spec_.actions = 18;
    spec_.action_factors = {3, 3, 2};
    spec_.reward_channels = {"Walk"};
    spec_.setups = {"corridor"};
    spec_.max_episode_steps = 50;
  }
  const envs::EnvSpec& spec() const override { return spec_; }
  void setSetup(const std::string&) override {}
  void reset(std::uint64_t, std::span<float> observation) override {
    x_ = 0;
    steps_ = 0;
    observation[0] = static_cast<float>(x_);
  }
  envs::StepResult step(int action, std::span<float> observation, std::span<float> rewards) override {
    x_ += x_ >= 8 ? 1 : action % 3 - 1;
    ++steps_;
    observation[0] = static_cast<float>(x_);
    rewards[0] = 0;
    envs::StepResult r;
    r.terminated = x_ >= 10 || action / 9 == 0;
    r.truncated = !r.terminated && steps_ >= spec_.max_episode_steps;
    return r;
  }
  bt::Valuation conditions() const override { return 0; }
  void logState(std::span<double>) const override {}
  int elapsedSteps() const override { return steps_; }

 private:
  envs::EnvSpec spec_;
  int x_ = 0, steps_ = 0;
};

training::RunContext corridorRun() {
  training::RunContext run;
  run.config.method = training::Method::Btrl;
  training::StageConfig stage;
  stage.controller = "Walk";
  stage.setup = "corridor";
  stage.under_tree = false;
  run.config.stages = {stage};
  run.make_env = [] { return std::make_unique<Corridor>(); };
  run.spec = Corridor().spec();
  run.scripted["Walk"] = std::make_unique<rl::FixedActionPolicy>(2 + 9);  // factor 0 at +1, holding
  return run;
}

}  // namespace

TEST(FailureEscapes, AFailureIsEscapableExactlyFromTheStatesBeforeItBecameUnavoidable) {
  const training::RunContext run = corridorRun();
  training::EscapeOptions o;
  o.setup = "corridor";
  o.episodes = 3;
  o.horizon = 30;
  // The failing step is step 9, from x = 9; k = 1 replaces that step's own action.
  // k = 1, 2 start at x = 9, 8 (the slope: no escape); k = 3 at x = 7, where
  // standing still or walking back escapes (holding on, as the walker chose);
  // k = 10 at the start; k = 11 before it.
  o.lead_steps = {1, 2, 3, 5, 10, 11};
  const training::EscapeCheck c = training::checkFailureEscapes(run, o);
  EXPECT_EQ(c.failures, 3);
  EXPECT_EQ(c.successes + c.timeouts, 0);
  EXPECT_EQ(c.steps, 30);
  EXPECT_EQ(c.programs, 9 + 3 * 2 * 9);
  EXPECT_TRUE(c.node.empty());
  ASSERT_EQ(c.leads.size(), 6u);
  const long expected_escapable[] = {0, 0, 3, 3, 3, 0};
  const long expected_failures[] = {3, 3, 3, 3, 3, 0};
  for (std::size_t i = 0; i < c.leads.size(); ++i) {
    SCOPED_TRACE("k = " + std::to_string(c.leads[i].lead));
    EXPECT_EQ(c.leads[i].failures, expected_failures[i]);
    EXPECT_EQ(c.leads[i].escapable, expected_escapable[i]);
    EXPECT_EQ(c.leads[i].mask_open, expected_failures[i]);        // unmasked: always open
    EXPECT_EQ(c.leads[i].escape_allowed, expected_escapable[i]);  // ... and every escape allowed
  }
  // A horizon too short to see the slope's end counts the slope's states as escapes.
  o.horizon = 1;
  o.lead_steps = {2};
  EXPECT_EQ(training::checkFailureEscapes(run, o).leads[0].escapable, 3);
}

TEST(FailureEscapes, NamesTheSetUpsItCanCheckAndRefusesAnUnfactoredActionSpace) {
  training::RunContext run = corridorRun();
  training::EscapeOptions o;
  o.setup = "MoveToItem";
  try {
    training::checkFailureEscapes(run, o);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'MoveToItem'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("corridor"), std::string::npos) << e.what();
  }
  o.setup = "corridor";
  o.episodes = 0;
  EXPECT_THROW(training::checkFailureEscapes(run, o), std::invalid_argument);
}
