// The actor under the goal-reach tree, with the real environment, networks and an
// estimator whose output layer is set by hand, so that its mask is known exactly.
#include <gtest/gtest.h>

#include <cmath>

#include "cbtrl/actors/actor_loop.h"
#include "cbtrl/btxml/xml_loader.h"
#include "cbtrl/envs/goal_reach_2d.h"
#include "cbtrl/envs/warehouse.h"
#include "cbtrl/training/run_recorder.h"

using namespace cbtrl;

namespace {

struct Fixture {
  analysis::ConvergenceAnalysis analysis{btxml::loadTreeFile(std::string(CBTRL_SOURCE_DIR) + "/trees/goal_reach_2d.xml")};
  rl::ActorCritic safety{rl::ActorCriticSpec{4, 25, {16}}, 1};
  rl::ActorCritic goal{rl::ActorCriticSpec{4, 25, {16}}, 2};
  rl::ActorCriticPolicy safety_policy{safety}, goal_policy{goal};
  rl::FeasibilityEstimator estimator{4, 25, rl::FeasibilityConfig{.hidden = {8}}, 3};

  // Q(x, u) = bias_u: output weights 0, biases +1 for the allowed, -1 for the others.
  void allowOnly(const std::vector<int>& allowed) {
    auto p = estimator.network().parameters();
    const std::size_t out_w = p.size() - 25 - 25 * 8;
    for (std::size_t i = out_w; i < p.size() - 25; ++i) p[i] = 0.0f;
    for (int a = 0; a < 25; ++a) p[p.size() - 25 + a] = -1.0f;
    for (int a : allowed) p[p.size() - 25 + a] = 1.0f;
  }

  std::unique_ptr<actors::ActorLoop> make(const actors::ActorConfig& c) {
    auto loop = std::make_unique<actors::ActorLoop>([] { return std::make_unique<envs::GoalReach2d>(); }, analysis, c);
    loop->setPolicy("Safety", &safety_policy);
    loop->setPolicy("Goal", &goal_policy);
    loop->setEstimator(2, &estimator, 7);
    return loop;
  }
};

}  // namespace

TEST(ActorLoop, TheActiveNodeActsAndTransitionsCarryWhatLearnersNeed) {
  Fixture f;
  actors::ActorConfig c;
  c.num_envs = 3;
  c.learning_controller = "Goal";
  c.seed = 5;
  auto loop = f.make(c);
  const rl::TransitionBatch b = loop->collect(300);
  ASSERT_EQ(b.size(), 900);
  const int safe = f.analysis.tree().conditionIndex("Safe");
  int cuts = 0;
  for (int i = 0; i < b.size(); ++i) {
    const bool in_unsafe = !((b.conditions[i] >> safe) & 1U);
    EXPECT_EQ(b.node[i], in_unsafe ? 1 : 2) << "Safety runs exactly in U";
    EXPECT_TRUE(std::isfinite(b.log_prob[i]) && b.log_prob[i] < 0.0f) << "behaviour log-probabilities are recorded";
    if (b.flags[i] & rl::kCut) {
      ++cuts;
      const bool next_unsafe = !((b.next_conditions[i] >> safe) & 1U);
      EXPECT_NE(in_unsafe, next_unsafe) << "a cut is a change of the active node";
    }
  }
  EXPECT_GT(cuts, 0) << "random policies wander into U";
}

TEST(ActorLoop, ProgressConstraintsMaskTheActiveNodesActions) {
  Fixture f;
  f.allowOnly({3, 17});
  actors::ActorConfig c;
  c.num_envs = 2;
  c.learning_controller = "Goal";
  c.progress_constraints = true;
  auto loop = f.make(c);
  const rl::TransitionBatch b = loop->collect(200);
  int goal_steps = 0;
  for (int i = 0; i < b.size(); ++i) {
    if (b.node[i] != 2) {
      EXPECT_EQ(b.maskOf(i)[0], (std::uint64_t{1} << 25) - 1) << "Safety's C_1 is everything: no mask";
      continue;
    }
    ++goal_steps;
    EXPECT_TRUE(b.action[i] == 3 || b.action[i] == 17) << "masked action taken: " << b.action[i];
    EXPECT_EQ(b.maskOf(i)[0], (std::uint64_t{1} << 3) | (std::uint64_t{1} << 17));
    EXPECT_EQ(b.estimator_version[i], 7u);
  }
  EXPECT_GT(goal_steps, 100);

  // Nothing feasible: the least-bad action (largest Q) is allowed, and counted.
  f.allowOnly({});
  auto p = f.estimator.network().parameters();
  p[p.size() - 25 + 11] = -0.5f;
  auto fallback_loop = f.make(c);
  const rl::TransitionBatch fb = fallback_loop->collect(50);
  for (int i = 0; i < fb.size(); ++i) {
    if (fb.node[i] == 2) {
      EXPECT_EQ(fb.action[i], 11);
    }
  }
  int fallbacks = 0;
  for (const auto& e : fallback_loop->runEpisodes(2)) fallbacks += e.mask_fallbacks;
  EXPECT_GT(fallbacks, 0);
}

TEST(ActorLoop, ANodesOwnThresholdReplacesTheConfigsForItsMasks) {
  Fixture f;
  f.allowOnly({3, 17});  // Q = +1 for 3 and 17, -1 for the rest
  actors::ActorConfig c;
  c.num_envs = 2;
  c.learning_controller = "Goal";
  c.progress_constraints = true;
  c.record_next_masks = true;
  c.mask_threshold = 0.0f;
  c.node_mask_thresholds = {{"Goal", -1.5f}};  // below every Q: Goal's mask allows all 25
  auto loop = f.make(c);
  const rl::TransitionBatch b = loop->collect(200);
  int goal_steps = 0;
  for (int i = 0; i < b.size(); ++i) {
    if (b.node[i] != 2) continue;
    ++goal_steps;
    EXPECT_EQ(b.maskOf(i)[0], (std::uint64_t{1} << 25) - 1) << "step " << i;
  }
  EXPECT_GT(goal_steps, 100);
  c.node_mask_thresholds = {{"Fly", 0.5f}};
  EXPECT_THROW(f.make(c), std::invalid_argument) << "a threshold for a node the tree lacks";
}

TEST(ActorLoop, PenaltyAndViolationsOnLeavingTheConvergenceSet) {
  Fixture f;
  actors::ActorConfig c;
  c.num_envs = 4;
  c.learning_controller = "Goal";
  c.penalty = 100.0f;
  auto loop = f.make(c);
  const rl::TransitionBatch b = loop->collect(450);  // not a multiple of the 200-step truncation: episodes are running at the end
  const int safe = f.analysis.tree().conditionIndex("Safe");
  int violations = 0;
  for (int i = 0; i < b.size(); ++i) {
    const bool leaves = b.node[i] == 2 && ((b.conditions[i] >> safe) & 1U) && !((b.next_conditions[i] >> safe) & 1U);
    if (leaves) {
      ++violations;
      EXPECT_LT(b.reward[i], -99.0f) << "BT-Penalty: P on leaving C_Goal";
    } else if (b.node[i] == 2) {
      EXPECT_GT(b.reward[i], -2.0f) << "no penalty otherwise: r_2 = -d / 13";
    }
  }
  EXPECT_GT(violations, 0);
  int counted = 0, events = 0;
  for (const auto& e : loop->takeFinishedEpisodes()) {
    EXPECT_TRUE(e.complete);
    counted += e.violations, events += static_cast<int>(e.violation_events.size());
  }
  const auto cut = loop->takeUnfinishedEpisodes();
  EXPECT_EQ(cut.size(), 4u) << "every environment was inside an episode when the collect ended";
  int cut_violations = 0;
  for (const auto& e : cut) {
    EXPECT_FALSE(e.complete);
    EXPECT_GT(e.steps, 0);
    cut_violations += e.violations, events += static_cast<int>(e.violation_events.size());
  }
  EXPECT_EQ(counted + cut_violations, violations) << "finished and cut episodes together count every violating step";
  EXPECT_EQ(events, violations);
  const training::EpisodeTotals totals = training::EpisodeTotals::of(cut);
  EXPECT_EQ(totals.episodes, 0) << "a cut episode is not an episode of the success rate";
  EXPECT_EQ(totals.violations, cut_violations);
  EXPECT_TRUE(loop->takeUnfinishedEpisodes().empty()) << "the environments started new episodes, not yet stepped";
}

TEST(ActorLoop, EvaluationEpisodesAreReproducible) {
  Fixture f;
  actors::ActorConfig c;
  c.num_envs = 1;
  c.greedy = true;
  c.seed = 11;
  auto a = f.make(c);
  auto b = f.make(c);
  const auto ea = a->runEpisodes(5), eb = b->runEpisodes(5);
  ASSERT_EQ(ea.size(), 5u);
  for (std::size_t i = 0; i < ea.size(); ++i) {
    EXPECT_EQ(ea[i].steps, eb[i].steps);
    EXPECT_DOUBLE_EQ(ea[i].episode_return, eb[i].episode_return);
    EXPECT_TRUE(ea[i].success || ea[i].timeout);
  }
}

TEST(ActorLoop, EvaluationEpisodesAreTheSameWhateverTheNumberOfEnvironments) {
  // Episode k starts from a state of the seed and k alone; greedy policies and
  // masks are deterministic, so running the episodes in 1 or 7 parallel slots
  // gives the same episodes (the batch sizes of the forward passes differ, so this
  // also checks that batching does not change a greedy decision here).
  Fixture f;
  f.allowOnly({0, 3, 7, 12, 17, 24});
  std::vector<std::vector<actors::EpisodeRecord>> runs;
  for (const int envs : {1, 7}) {
    actors::ActorConfig c;
    c.num_envs = envs;
    c.greedy = true;
    c.progress_constraints = true;
    c.seed = 11;
    runs.push_back(f.make(c)->runEpisodes(20));
  }
  ASSERT_EQ(runs[0].size(), 20u);
  ASSERT_EQ(runs[1].size(), 20u);
  for (std::size_t k = 0; k < 20; ++k) {
    EXPECT_EQ(runs[0][k].id, k);
    EXPECT_EQ(runs[1][k].id, k);
    EXPECT_EQ(runs[0][k].steps, runs[1][k].steps) << "episode " << k;
    EXPECT_EQ(runs[0][k].success, runs[1][k].success) << "episode " << k;
    EXPECT_EQ(runs[0][k].violations, runs[1][k].violations) << "episode " << k;
    EXPECT_DOUBLE_EQ(runs[0][k].episode_return, runs[1][k].episode_return) << "episode " << k;
  }
}

TEST(ActorLoop, RehearsedSetUpsShareTheEnvironmentsAndAnswerForTheirOwnNodes) {
  // The warehouse's Move serves MoveToItem and MoveToGoal: trained for the second,
  // it keeps running the first's set-up in every other environment.
  const analysis::ConvergenceAnalysis analysis{btxml::loadTreeFile(std::string(CBTRL_SOURCE_DIR) + "/trees/warehouse.xml")};
  rl::ActorCritic move{rl::ActorCriticSpec{37, 6250, {16}}, 4};
  rl::ActorCriticPolicy policy{move};
  actors::ActorConfig c;
  c.num_envs = 4;
  c.under_tree = false;
  c.acting_controller = c.learning_controller = "Move";
  c.setup = c.acting_node = "MoveToGoal";
  c.rehearsals = {{"MoveToItem", "MoveToItem"}};
  c.seed = 3;
  const auto make_env = [] { return std::make_unique<envs::Warehouse>(); };
  actors::ActorLoop loop(make_env, analysis, c);
  loop.setPolicy("Move", &policy);
  const rl::TransitionBatch b = loop.collect(20);
  int to_item = 0, to_goal = 0;
  for (const auto& n : analysis.progression()) {
    if (n.name == "MoveToItem") to_item = n.index;
    if (n.name == "MoveToGoal") to_goal = n.index;
  }
  const int have_item = analysis.tree().conditionIndex("HaveItem");
  ASSERT_EQ(b.size(), 80);
  for (int i = 0; i < b.size(); ++i) {
    const bool own = b.env[i] % 2 == 0;
    EXPECT_EQ(b.node[i], own ? to_goal : to_item) << "environment " << b.env[i];
    EXPECT_EQ((b.conditions[i] >> have_item) & 1U, own ? 1U : 0U) << "MoveToGoal starts hold the item, MoveToItem's do not";
  }

  c.rehearsals = {{"Grasp", "Grasp"}};
  EXPECT_THROW(actors::ActorLoop(make_env, analysis, c), std::invalid_argument) << "Grasp is not one of Move's nodes";
  c.under_tree = true;
  c.rehearsals = {{"MoveToItem", "MoveToItem"}};
  EXPECT_THROW(actors::ActorLoop(make_env, analysis, c), std::invalid_argument) << "the tree picks who acts";
}

// The networks see what EnvSpec says: (raw - offset) / scale, clipped where a clip
// is given. The warehouse's target - end effector (28-30) is in 0.37 m units,
// clipped at +-3: fine beside the table (Place), saturated across the floor.
TEST(ActorLoop, ObservationsReachTheNetworksScaledAndClippedAsTheEnvironmentSays) {
  const analysis::ConvergenceAnalysis analysis{btxml::loadTreeFile(std::string(CBTRL_SOURCE_DIR) + "/trees/warehouse.xml")};
  const auto make_env = [] { return std::make_unique<envs::Warehouse>(); };
  const envs::EnvSpec spec = envs::Warehouse{}.spec();
  ASSERT_EQ(spec.observation_clip.size(), 37u);
  for (int k = 28; k < 31; ++k) EXPECT_EQ(spec.observation_clip[static_cast<std::size_t>(k)], 3.0f);
  auto collect = [&](const std::string& controller, const std::string& setup) {
    rl::ActorCritic net{rl::ActorCriticSpec{37, 6250, {16}}, 4};
    rl::ActorCriticPolicy policy{net};
    actors::ActorConfig c;
    c.num_envs = 4;
    c.under_tree = false;
    c.acting_controller = c.learning_controller = controller;
    c.setup = c.acting_node = setup;
    c.seed = 5;
    actors::ActorLoop loop(make_env, analysis, c);
    loop.setPolicy(controller, &policy);
    return loop.collect(10);
  };
  int saturated = 0, fine = 0;
  const rl::TransitionBatch far = collect("Move", "MoveToGoal");
  for (int i = 0; i < far.size(); ++i) {
    for (int k = 28; k < 31; ++k) {
      const float v = far.observation(i)[static_cast<std::size_t>(k)];
      ASSERT_LE(std::abs(v), 3.0f);
      saturated += std::abs(v) == 3.0f;
    }
  }
  const rl::TransitionBatch near = collect("Place", "Place");
  for (int i = 0; i < near.size(); ++i) {
    const float dx = near.observation(i)[28], dy = near.observation(i)[29];
    ASSERT_LE(std::abs(dx), 3.0f);
    fine += std::hypot(dx, dy) > 0.3f && std::abs(dx) < 3.0f && std::abs(dy) < 3.0f;  // 0.1-1.1 m away, resolved
  }
  EXPECT_GT(saturated, far.size() / 2) << "across the floor the target is more than 1.1 m away";
  EXPECT_GT(fine, near.size() / 2) << "beside the table the offset is resolved, not clipped";
}
