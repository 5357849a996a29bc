// evaluation.keep_best: the stage's best policy by its periodic evaluations, with
// the estimators that masked it, is put back at the stage's end as new versions.
#include <gtest/gtest.h>

#include "cbtrl/btxml/xml_loader.h"
#include "cbtrl/training/best_policy.h"

using namespace cbtrl;

namespace {
std::vector<float> parameters(const learner::ControllerLearner& l) { return l.snapshots().at(0).values; }
}  // namespace

TEST(BestPolicy, PutsBackTheFirstBestEvaluatedPolicyAndItsEstimatorsAsNewVersions) {
  const analysis::ConvergenceAnalysis analysis{btxml::loadTreeFile(std::string(CBTRL_SOURCE_DIR) + "/trees/goal_reach_2d.xml")};
  rl::FeasibilityConfig fc;
  fc.hidden = {8};
  feasibility::FeasibilityTrainer trainer(analysis, 4, 25, fc, 5);
  ASSERT_EQ(trainer.constraints(), std::vector<int>{2});
  learner::DqnLearnerSettings settings;
  settings.dqn.hidden = {8};
  auto learner = learner::makeDqnLearner("Goal", {2}, 4, 25, settings, 3);
  training::BestPolicy best;
  EXPECT_FALSE(best.restore(*learner, &trainer)) << "nothing offered: nothing to put back";

  const std::vector<float> policy_at_best = parameters(*learner);
  const std::vector<float> estimator_at_best = trainer.snapshot(2).values;
  best.offer(*learner, &trainer, {2}, 0.6, 1000);
  // Later networks: a worse policy, then one as good (the first best is kept on ties).
  auto moved = learner::makeDqnLearner("Goal", {2}, 4, 25, settings, 4)->snapshots();
  moved[0].version = learner->version() + 5;
  learner->load(moved);
  feasibility::FeasibilityTrainer other(analysis, 4, 25, fc, 9);
  nn::ParameterSnapshot newer_estimator = other.snapshot(2);
  newer_estimator.version = 7;
  trainer.load(2, newer_estimator);
  ASSERT_NE(parameters(*learner), policy_at_best);
  ASSERT_NE(trainer.snapshot(2).values, estimator_at_best);
  best.offer(*learner, &trainer, {2}, 0.4, 2000);
  best.offer(*learner, &trainer, {2}, 0.6, 3000);
  EXPECT_EQ(best.success(), 0.6);
  EXPECT_EQ(best.controllerSteps(), 1000);

  const std::uint64_t policy_version = learner->version();
  ASSERT_TRUE(best.restore(*learner, &trainer));
  EXPECT_EQ(parameters(*learner), policy_at_best);
  EXPECT_EQ(trainer.snapshot(2).values, estimator_at_best);
  EXPECT_EQ(learner->version(), policy_version + 1) << "versions only advance, so every copy takes the kept networks";
  EXPECT_EQ(trainer.version(2), 8u);
}
