// The feasibility trainer's dataset: one store of transitions shared by every
// constraint, each constraint's labels computed from the stored condition bits,
// and a batch that does not fit refused whole.
#include <gtest/gtest.h>

#include "cbtrl/btxml/xml_loader.h"
#include "cbtrl/feasibility/feasibility_trainer.h"

using namespace cbtrl;

namespace {

analysis::ConvergenceAnalysis warehouseTree() {
  return analysis::ConvergenceAnalysis(btxml::loadTreeFile(std::string(CBTRL_SOURCE_DIR) + "/trees/warehouse.xml"));
}

// Transitions of 3 observations over 6 actions with the given condition bits.
rl::TransitionBatch batchOf(const std::vector<std::pair<std::uint64_t, std::uint64_t>>& conditions) {
  rl::TransitionBatch b;
  b.observations = 3;
  b.mask_words = 1;
  for (std::size_t i = 0; i < conditions.size(); ++i) {
    b.env.push_back(0);
    b.episode.push_back(0);
    b.node.push_back(1);
    for (int d = 0; d < 3; ++d) {
      b.obs.push_back(static_cast<float>(i) + 0.1f * static_cast<float>(d));
      b.next_obs.push_back(static_cast<float>(i) + 0.5f);
    }
    b.action.push_back(static_cast<int>(i % 6));
    b.reward.push_back(0);
    b.flags.push_back(0);
    b.mask.push_back(0x3f);
    b.next_mask.push_back(0x3f);
    b.log_prob.push_back(0);
    b.value.push_back(0);
    b.conditions.push_back(conditions[i].first);
    b.next_conditions.push_back(conditions[i].second);
    b.policy_version.push_back(0);
    b.estimator_version.push_back(0);
  }
  return b;
}

}  // namespace

TEST(FeasibilityTrainer, EveryConstraintLabelsTheOneSharedStoreFromItsConditionBits) {
  const auto analysis = warehouseTree();
  const bt::Tree& tree = analysis.tree();
  const auto bit = [&](const char* name) { return std::uint64_t{1} << tree.conditionIndex(name); };
  const std::uint64_t safe = bit("Safe"), have = bit("HaveItem"), at_goal = bit("AtGoal");
  feasibility::FeasibilityTrainer trainer(analysis, 3, 6, rl::FeasibilityConfig{.hidden = {4}}, 1);
  // Every node but none: SelectNewItem's C (Safe && ItemPlaced) is not everything either.
  ASSERT_EQ(trainer.constraints(), (std::vector<int>{1, 2, 3, 4, 5}));
  // Holding the item at the goal, then dropping it there; then the forklift comes near an empty robot.
  trainer.add(batchOf({{safe | have | at_goal, safe | at_goal}, {safe, 0}}));
  EXPECT_EQ(trainer.datasetSize(), 2);
  EXPECT_EQ(trainer.bytesPerTransition(), 2 * 3 * sizeof(float) + sizeof(int) + 1 + 16 + 2 * 5);
  // Place (node 4): C = Safe && (ItemPlaced || (HaveItem && AtGoal)); MoveToItem (node 1): C = Safe.
  const rl::FeasibilityDataset& place = trainer.dataset(4);
  const rl::FeasibilityDataset& move = trainer.dataset(1);
  EXPECT_EQ(place.label(0), 1);
  EXPECT_EQ(place.nextLabel(0), -1) << "the drop leaves Place's C";
  EXPECT_EQ(move.label(0), 1);
  EXPECT_EQ(move.nextLabel(0), 1) << "still Safe: inside MoveToItem's C";
  EXPECT_EQ(move.nextLabel(1), -1) << "not Safe";
  EXPECT_EQ(place.boundaryRows(), (std::vector<int>{0})) << "row 1 starts outside Place's C";
  EXPECT_EQ(move.boundaryRows(), (std::vector<int>{1}));
  // Operating regions, from x's bits: Place acts holding the item at the goal,
  // MoveToItem with nothing in hand or near.
  EXPECT_EQ(place.operatingRows(), (std::vector<int>{0}));
  EXPECT_EQ(move.operatingRows(), (std::vector<int>{1}));
  // The observations are the store's rows, the same for every constraint.
  EXPECT_EQ(place.observation(1).data(), move.observation(1).data());
  EXPECT_FLOAT_EQ(move.nextObservation(1)[0], 1.5f);
  // Training on the shared rows works for every constraint.
  for (const int node : trainer.constraints()) EXPECT_EQ(trainer.train(node, 3).updates, 3);
}

TEST(FeasibilityTrainer, ABatchThatDoesNotFitIsRefusedWholeWithWhatIsWrong) {
  const auto analysis = warehouseTree();
  feasibility::FeasibilityTrainer trainer(analysis, 3, 6, rl::FeasibilityConfig{.hidden = {4}}, 1);
  trainer.add(batchOf({{1, 1}}));
  auto refused = [&](const rl::TransitionBatch& b) {
    try {
      trainer.add(b);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  rl::TransitionBatch short_obs = batchOf({{1, 1}, {1, 1}});
  short_obs.next_obs.pop_back();
  EXPECT_NE(refused(short_obs).find("inconsistent lengths"), std::string::npos);
  rl::TransitionBatch nan = batchOf({{1, 1}, {1, 1}});
  nan.obs[4] = std::nanf("");
  EXPECT_NE(refused(nan).find("transition 1 has a non-finite observation"), std::string::npos);
  rl::TransitionBatch far = batchOf({{1, 1}, {1, 1}});
  far.action[1] = 6;
  EXPECT_NE(refused(far).find("action 6 out of range"), std::string::npos);
  rl::TransitionBatch masked = batchOf({{1, 1}});
  masked.mask[0] = 0x3e;  // action 0 forbidden, but taken
  EXPECT_NE(refused(masked).find("forbidden by its own mask"), std::string::npos);
  rl::TransitionBatch wide = batchOf({{1, 1}});
  wide.observations = 4;
  EXPECT_NE(refused(wide).find("observations of 4 values, expected 3"), std::string::npos);
  EXPECT_EQ(trainer.datasetSize(), 1) << "nothing of a refused batch is stored";
}
