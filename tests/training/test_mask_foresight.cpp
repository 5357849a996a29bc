// The masks' foresight over a dataset: which states count k steps before a
// violation, which count as clean, and where episodes begin and end.
#include <gtest/gtest.h>

#include "cbtrl/btxml/xml_loader.h"
#include "cbtrl/training/mask_foresight.h"

using namespace cbtrl;

namespace {

struct Row {
  std::uint32_t env;
  std::uint64_t episode;
  int node;
  float x0;  ///< Q of every action at this state
  bool safe_after;
  std::uint8_t flags = 0;
  int action = 0;
};

rl::TransitionBatch batchOf(const std::vector<Row>& rows, std::uint64_t safe) {
  rl::TransitionBatch b;
  b.observations = 2;
  b.mask_words = 1;
  for (const Row& r : rows) {
    b.env.push_back(r.env);
    b.episode.push_back(r.episode);
    b.node.push_back(r.node);
    b.obs.insert(b.obs.end(), {r.x0, 0.0f});
    b.next_obs.insert(b.next_obs.end(), {0.0f, 0.0f});
    b.action.push_back(r.action);
    b.reward.push_back(0);
    b.flags.push_back(r.flags);
    b.mask.push_back(0x7);
    b.next_mask.push_back(0x7);
    b.log_prob.push_back(0);
    b.value.push_back(0);
    b.conditions.push_back(safe);
    b.next_conditions.push_back(r.safe_after ? safe : 0);
    b.policy_version.push_back(0);
    b.estimator_version.push_back(0);
  }
  return b;
}

}  // namespace

TEST(MaskForesight, CountsTheStatesKStepsBeforeEachViolationWithinItsEpisodeAndNodeAndTheCleanOnes) {
  const analysis::ConvergenceAnalysis analysis(btxml::loadTreeFile(std::string(CBTRL_SOURCE_DIR) + "/trees/warehouse.xml"));
  const std::uint64_t safe = std::uint64_t{1} << analysis.tree().conditionIndex("Safe");
  // Node 1 (MoveToItem, C = Safe) at threshold 0.5; Q(x, u) = x[0] for actions 0
  // and 1, and action 2 is always refused.
  training::ForesightOptions options;
  options.lead_steps = {1, 2, 4, 5, 10, 20};
  options.clean_stride = 7;
  training::ForesightScanner scanner(
      analysis, {1}, {0.5f}, 3, [](int, std::span<const float> x, std::span<float> q) { q[0] = q[1] = x[0], q[2] = -1; },
      options);
  std::vector<Row> env0, env1;
  // Env 0, episode 1: 12 steps, open (x0 = 1) for the first 7, then closed; Grasp
  // (node 2) acts at step 8; the last step leaves Safe and ends the episode.
  for (int r = 0; r < 12; ++r) {
    env0.push_back(
        {0, 1, r == 8 ? 2 : 1, r <= 6 ? 1.0f : 0.0f, r < 11, r == 11 ? std::uint8_t{rl::kTerminated} : std::uint8_t{0}});
  }
  // Episode 3: 3 open steps, the last leaves Safe by the refused action 2; its
  // leads never reach back into episode 1.
  for (int r = 0; r < 3; ++r) {
    env0.push_back({0, 3, 1, 1.0f, r < 2, r == 2 ? std::uint8_t{rl::kTerminated} : std::uint8_t{0}, r == 2 ? 2 : 0});
  }
  // Env 1, episode 2: 14 safe steps alternating open and closed, with no end flag:
  // episode 4 begins the next one. Episodes 4 and 5 end at their goal (terminated
  // in C), 4 by an allowed action, 5 by the refused action 2.
  for (int r = 0; r < 14; ++r) env1.push_back({1, 2, 1, r % 2 == 0 ? 1.0f : 0.0f, true});
  env1.push_back({1, 4, 1, 1.0f, true});
  env1.push_back({1, 4, 1, 1.0f, true, std::uint8_t{rl::kTerminated}});
  env1.push_back({1, 5, 1, 1.0f, true, std::uint8_t{rl::kTerminated}, 2});
  // Interleaved as actors send them: a batch holds steps of both environments.
  std::vector<Row> first(env0.begin(), env0.begin() + 8), second(env0.begin() + 8, env0.end());
  first.insert(first.end(), env1.begin(), env1.begin() + 5);
  second.insert(second.end(), env1.begin() + 5, env1.end());
  scanner.add("actor-a", batchOf(first, safe));
  scanner.add("actor-a", batchOf(second, safe));
  const training::ForesightCheck c = scanner.finish();

  EXPECT_EQ(c.transitions, 32);
  EXPECT_EQ(c.episodes, 5);
  ASSERT_EQ(c.nodes.size(), 1u);
  const training::NodeForesight& n = c.nodes[0];
  EXPECT_EQ(n.name, "MoveToItem");
  EXPECT_EQ(n.violations, 2);
  // k = 1, 2: both violations (episode 1 closed, episode 3 open); k = 4: episode
  // 1's state under Grasp is left out, episode 3 is shorter; k = 5, 10: episode 1
  // only (closed at step 7, open at step 2); k = 20: no episode that long.
  EXPECT_EQ(n.lead_states, (std::vector<long>{2, 2, 0, 1, 1, 0}));
  EXPECT_DOUBLE_EQ(n.lead_open[0], 0.5);
  EXPECT_DOUBLE_EQ(n.lead_open[1], 0.5);
  EXPECT_DOUBLE_EQ(n.lead_open[3], 0.0);
  EXPECT_DOUBLE_EQ(n.lead_open[4], 1.0);
  // The action taken: episode 3's violating action is refused although its state is open.
  EXPECT_DOUBLE_EQ(n.lead_taken[0], 0.0);
  EXPECT_DOUBLE_EQ(n.lead_taken[1], 0.5);
  EXPECT_DOUBLE_EQ(n.lead_taken[4], 1.0);
  // Clean: episode 2's steps 0 and 7 (open, closed) and the first steps of
  // episodes 4 and 5 (open); the violating episodes' states are not.
  EXPECT_EQ(n.clean_states, 4);
  EXPECT_DOUBLE_EQ(n.clean_open, 3.0 / 4.0);
  EXPECT_DOUBLE_EQ(n.clean_allowed, 3 * (2.0 / 3.0) / 4.0);  // two of the three actions at the open ones
  EXPECT_EQ(n.finishes, 2);
  EXPECT_DOUBLE_EQ(n.finish_taken, 0.5);
}

TEST(MaskForesight, RefusesLeadStepsBelowOneAndAThresholdListOfAnotherLength) {
  const analysis::ConvergenceAnalysis analysis(btxml::loadTreeFile(std::string(CBTRL_SOURCE_DIR) + "/trees/warehouse.xml"));
  const training::QFunction q = [](int, std::span<const float>, std::span<float>) {};
  training::ForesightOptions zero;
  zero.lead_steps = {0, 5};
  EXPECT_THROW(training::ForesightScanner(analysis, {1}, {0.5f}, 3, q, zero), std::invalid_argument);
  EXPECT_THROW(training::ForesightScanner(analysis, {1, 3}, {0.5f}, 3, q), std::invalid_argument);
}

TEST(MaskForesight, ABatchThatDoesNotFitIsRefusedWholeAndNamesItsProducer) {
  const analysis::ConvergenceAnalysis analysis(btxml::loadTreeFile(std::string(CBTRL_SOURCE_DIR) + "/trees/warehouse.xml"));
  const std::uint64_t safe = std::uint64_t{1} << analysis.tree().conditionIndex("Safe");
  training::ForesightScanner scanner(
      analysis, {1}, {0.5f}, 3, [](int, std::span<const float>, std::span<float> q) { std::fill(q.begin(), q.end(), 1.0f); });
  rl::TransitionBatch short_obs = batchOf({{0, 1, 1, 1.0f, true}, {0, 1, 1, 1.0f, true}}, safe);
  short_obs.obs.pop_back();  // the CRC of a log record can be right and its arrays still not fit
  rl::TransitionBatch bad_action = batchOf({{0, 1, 1, 1.0f, true}}, safe);
  bad_action.action[0] = 7;  // the scanner was told of 3 actions
  bad_action.mask[0] = ~std::uint64_t{0};
  for (const rl::TransitionBatch* bad : {&short_obs, &bad_action}) {
    try {
      scanner.add("actor-x", *bad);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("actor-x"), std::string::npos) << e.what();
    }
  }
  scanner.add("actor-x", batchOf({{0, 1, 1, 1.0f, true, std::uint8_t{rl::kTruncated}}}, safe));
  const training::ForesightCheck c = scanner.finish();
  EXPECT_EQ(c.transitions, 1) << "nothing of the refused batches";
  EXPECT_EQ(c.episodes, 1);
}
