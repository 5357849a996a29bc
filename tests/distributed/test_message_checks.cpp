// Weights, run control and statistics from the network are checked against the
// run before a process acts on them; what does not fit is dropped and counted
// under its sender, never the end of the process (docs/reliability.md).
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "cbtrl/distributed/message_checks.h"
#include "cbtrl/distributed/network_exchange.h"

using namespace cbtrl;
using namespace cbtrl::distributed;

namespace {
training::TrainConfig shortConfig() {
  return training::loadTrainConfig(std::string(CBTRL_SOURCE_DIR) + "/tests/data/cbtrl_short.yaml");
}
}  // namespace

TEST(NetworkInbox, WeightsThatDoNotFitTheRunAreDroppedAndCountedAndNothingLoadedChanges) {
  auto run = training::makeRunContext(shortConfig());
  auto source = training::makeRunContext(shortConfig());  // another process's copy: the sender
  std::ostringstream log;
  Rejections rejected("actor-0", log);
  NetworkInbox inbox(*run, {}, rejected);
  const std::vector<float> before = run->feasibility->snapshot(2).values;

  auto estimator = [&](std::uint64_t version) {
    transport::ReceivedWeights w{"estimator/node2", 1, source->feasibility->snapshot(2)};
    w.snapshot.version = version;
    w.snapshot.values[0] += 1.0f;  // differs from what the inbox's run holds
    return w;
  };
  transport::ReceivedWeights nan = estimator(5);
  nan.snapshot.values[3] = std::nanf("");
  EXPECT_FALSE(inbox.apply(nan));
  transport::ReceivedWeights short_one = estimator(6);
  short_one.snapshot.values.pop_back();
  EXPECT_FALSE(inbox.apply(short_one));
  transport::ReceivedWeights late_stage = estimator(7);
  late_stage.stage = 2;  // the run has stages 0 and 1
  EXPECT_FALSE(inbox.apply(late_stage));
  transport::ReceivedWeights no_node = estimator(8);
  no_node.owner = "estimator/node7";
  EXPECT_FALSE(inbox.apply(no_node));
  transport::ReceivedWeights malformed = estimator(9);
  malformed.owner = "estimator/node2x";
  EXPECT_FALSE(inbox.apply(malformed));
  transport::ReceivedWeights stranger = estimator(10);
  stranger.owner = "somebody";
  EXPECT_FALSE(inbox.apply(stranger));
  transport::ReceivedWeights part = {"controller/Goal/9", 1, source->learners.at("Goal")->snapshots().at(0)};
  EXPECT_FALSE(inbox.apply(part));
  transport::ReceivedWeights unknown_controller = {"controller/Nobody/0", 1, part.snapshot};
  EXPECT_FALSE(inbox.apply(unknown_controller));

  EXPECT_EQ(run->feasibility->snapshot(2).values, before) << "nothing that was dropped was loaded";
  EXPECT_EQ(inbox.estimatorVersion(2), 0u);
  EXPECT_EQ(inbox.loads(), 0u);
  EXPECT_EQ(rejected.count(), 8);
  const auto table = rejected.toJson();
  EXPECT_EQ(table["estimator/node2"]["rejected"].get<long>(), 3);
  EXPECT_EQ(table["estimator/node2"]["first_reason"].get<std::string>(), "a parameter that is not finite");
  EXPECT_NE(table["estimator/node7"]["first_reason"].get<std::string>().find("no estimator for node 7"), std::string::npos);
  EXPECT_NE(table["controller/Goal/9"]["first_reason"].get<std::string>().find("has 2 networks"), std::string::npos)
      << table.dump();
  EXPECT_NE(log.str().find("actor-0: dropped weights version 5 from 'estimator/node2': a parameter that is not finite"),
            std::string::npos)
      << log.str();

  // A network that fits is loaded as before.
  EXPECT_TRUE(inbox.apply(estimator(11)));
  EXPECT_EQ(inbox.estimatorVersion(2), 11u);
  EXPECT_NE(run->feasibility->snapshot(2).values, before);
}

TEST(MessageChecks, RunControlMustNameAStageItsControllerAndTrainedControllers) {
  const training::TrainConfig config = shortConfig();
  transport::RunControl c;
  c.run = "r";
  c.stage = 1;
  c.learning_controller = "Goal";
  c.policy_versions = {{"Safety", 3}, {"Goal", 0}};
  EXPECT_EQ(controlProblem(c, config), "");
  c.stage = 5;
  EXPECT_EQ(controlProblem(c, config), "stage 5 of a run with 2");
  c.stage = 0;
  EXPECT_EQ(controlProblem(c, config), "learning controller 'Goal' in stage 0, which trains Safety");
  c.learning_controller = "Safety";
  c.policy_versions.emplace_back("Nobody", 1);
  EXPECT_EQ(controlProblem(c, config), "a policy version of 'Nobody', which this run does not train");
}

TEST(MessageChecks, StatisticsMustFitTheRunAndBeFinite) {
  RunShape shape;
  shape.stages = 2;
  shape.nodes = 2;
  shape.environments = 3;
  transport::ProcessStats s;
  s.process = "actor-0";
  s.active_nodes = {0, 2, 1};
  s.node_steps = {5, 10, 20};
  s.stage = 1;
  s.episodes = 10;
  s.successes = 4;
  s.mask_fallbacks = 30;  // per step: may exceed the episodes
  s.violations_by_stage = {1, 2};
  EXPECT_EQ(statsProblem(s, shape), "");
  s.successes = 11;
  EXPECT_EQ(statsProblem(s, shape), "11 successes in 10 episodes");
  s.successes = 4;
  s.episode_return_sum = std::nan("");
  EXPECT_EQ(statsProblem(s, shape), "a number that is not finite");
  s.episode_return_sum = 0;
  s.violations_by_stage.push_back(0);
  EXPECT_EQ(statsProblem(s, shape), "violations of 3 stages in a run with 2");
  s.violations_by_stage.pop_back();
  s.stage = 2;
  EXPECT_EQ(statsProblem(s, shape), "stage 2 of a run with 2");
  s.stage = 1;
  s.active_nodes = {0, 3, 1};
  EXPECT_EQ(statsProblem(s, shape), "active node 3 in a tree of 2 action nodes");
  s.active_nodes = {0, -1, 1};
  EXPECT_EQ(statsProblem(s, shape), "active node -1 in a tree of 2 action nodes");
  s.active_nodes = {0, 1, 1, 1};
  EXPECT_EQ(statsProblem(s, shape), "active nodes of 4 environment slots, an actor runs 3");
  s.active_nodes = {1};
  s.node_steps.push_back(1);
  EXPECT_EQ(statsProblem(s, shape), "steps of 4 nodes in a tree of 2 action nodes");
  s.node_steps.pop_back();
  // A replacement names another actor: not itself, not the learner (whose end the consumers would stop waiting for).
  s.supersedes = "actor-1";
  EXPECT_EQ(statsProblem(s, shape), "");
  s.supersedes = "actor-0";
  EXPECT_EQ(statsProblem(s, shape), "it supersedes 'actor-0', which cannot be another actor");
  s.supersedes = "learner";
  EXPECT_EQ(statsProblem(s, shape), "it supersedes 'learner', which cannot be another actor");
}
