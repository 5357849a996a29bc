// What the learner and the feasibility trainer let in from the network: batches
// that fit the run, and nothing else; the run goes on after a bad one.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "cbtrl/actors/actor_loop.h"
#include "cbtrl/distributed/batch_gate.h"
#include "cbtrl/training/run_setup.h"
#include "cbtrl/training/train_config.h"

using namespace cbtrl;
using distributed::BatchGate;

namespace {
struct Fixture {
  std::unique_ptr<training::RunContext> run =
      training::makeRunContext(training::loadTrainConfig(std::string(CBTRL_SOURCE_DIR) + "/tests/data/cbtrl_short.yaml"));
  transport::ReceivedTransitions good() {
    actors::ActorLoop actor(run->make_env, *run->analysis, training::actorConfigFor(run->config, 1, 5));
    training::connectPolicies(actor, *run);
    transport::ReceivedTransitions r;
    r.actor = "actor-0";
    r.sequence = 3;
    r.stage = 1;
    r.batch = actor.collect(4);
    return r;
  }
};
}  // namespace

TEST(BatchGate, ABatchThatDoesNotFitTheRunIsDroppedCountedPerSenderAndNamedOnce) {
  Fixture f;
  std::ostringstream log;
  BatchGate gate(distributed::shapeOf(*f.run), "learner", log);
  const transport::ReceivedTransitions ok = f.good();
  ASSERT_EQ(ok.batch.size(), 32);
  EXPECT_TRUE(gate.admit(ok));

  const std::vector<std::pair<std::string, std::function<void(transport::ReceivedTransitions&)>>> bad = {
      {"non-finite observation", [](auto& r) { r.batch.obs[5] = std::nanf(""); }},
      {"observations of 5 values, expected 4", [](auto& r) { r.batch.observations = 5; }},
      {"action 25 out of range", [](auto& r) { r.batch.action[2] = 25; }},
      {"environment 8 of an actor with 8", [](auto& r) { r.batch.env[7] = 8; }},
      {"stage 2 of a run with 2", [](auto& r) { r.stage = 2; }},
      {"inconsistent lengths", [](auto& r) { r.batch.reward.pop_back(); }},
      {"node 3 out of range", [](auto& r) { r.batch.node[0] = 3; }},
      {"non-finite reward", [](auto& r) { r.batch.reward[1] = INFINITY; }},
  };
  for (const auto& [reason, spoil] : bad) {
    transport::ReceivedTransitions r = ok;
    r.actor = "rogue";
    spoil(r);
    EXPECT_FALSE(gate.admit(r)) << reason;
  }
  EXPECT_EQ(gate.rejected(), static_cast<long>(bad.size()));
  const auto j = gate.toJson();
  EXPECT_EQ(j["rogue"]["rejected"], static_cast<long>(bad.size()));
  EXPECT_NE(j["rogue"]["first_reason"].get<std::string>().find("non-finite observation"), std::string::npos) << j.dump();
  EXPECT_FALSE(j.contains("actor-0")) << "a sender with nothing dropped is not listed";
  // Named once per sender, then only counted.
  const std::string text = log.str();
  EXPECT_NE(text.find("learner: dropped batch 3 from 'rogue': transition 1 has a non-finite observation value"),
            std::string::npos)
      << text;
  EXPECT_EQ(text.find("dropped", text.find("dropped") + 1), std::string::npos) << text;
  EXPECT_TRUE(gate.admit(ok)) << "the good sender is still let in";
}

TEST(BatchGate, InventedSenderNamesCannotGrowItsTableWithoutBound) {
  Fixture f;
  std::ostringstream log;
  BatchGate gate(distributed::shapeOf(*f.run), "feasibility", log);
  transport::ReceivedTransitions r = f.good();
  r.batch.action[0] = -1;
  for (int i = 0; i < 1000; ++i) {
    r.actor = "forged-" + std::to_string(i) + std::string(1, '\x07');
    EXPECT_FALSE(gate.admit(r));
  }
  const auto j = gate.toJson();
  EXPECT_LE(j.size(), 257u);
  EXPECT_EQ(j["(other senders)"]["rejected"], 1000 - 256);
  EXPECT_TRUE(j.contains("forged-0?")) << "names are made printable";
  EXPECT_EQ(gate.rejected(), 1000);
}
