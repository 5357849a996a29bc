// Uniform draws over a packed mask, and PPO's behaviour exploration
// (ActorCritic::setExploration): with probability epsilon an action uniform over
// the allowed set, its log-probability that of the mixture.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "cbtrl/rl/action_masks.h"
#include "cbtrl/rl/actor_critic.h"
#include "cbtrl/rl/masked_categorical.h"

namespace cbtrl::rl {
namespace {

// 130 actions (three words); allowed: every third, and the last one.
ActionMasks everyThird() {
  ActionMasks m(130, 1, false);
  for (int a = 0; a < 130; a += 3) m.set(0, a, true);
  m.set(0, 129, true);
  return m;
}

TEST(UniformAllowedAction, DrawsEveryAllowedActionEquallyOftenAndNoOther) {
  const ActionMasks m = everyThird();
  const int allowed = m.countAllowed(0);
  ASSERT_EQ(allowedCount(m.row(0), 130), allowed);
  std::mt19937_64 rng(7);
  std::vector<int> counts(130, 0);
  const int draws = 200000;
  for (int i = 0; i < draws; ++i) ++counts[static_cast<std::size_t>(uniformAllowedAction(m.row(0), 130, rng))];
  const double expected = static_cast<double>(draws) / allowed;
  double chi2 = 0;
  for (int a = 0; a < 130; ++a) {
    if (!m.allowed(0, a)) {
      EXPECT_EQ(counts[static_cast<std::size_t>(a)], 0) << "masked action " << a;
      continue;
    }
    chi2 += std::pow(counts[static_cast<std::size_t>(a)] - expected, 2) / expected;
  }
  EXPECT_LT(chi2, 100.0);  // 44 allowed actions, 43 degrees of freedom: the 99.99% quantile is about 85
}

TEST(UniformAllowedAction, AnEmptyMaskMeansEveryActionAndAClosedOneIsAnError) {
  std::mt19937_64 rng(3);
  EXPECT_EQ(allowedCount({}, 25), 25);
  for (int i = 0; i < 1000; ++i) {
    const int a = uniformAllowedAction({}, 25, rng);
    EXPECT_GE(a, 0);
    EXPECT_LT(a, 25);
  }
  const ActionMasks closed(130, 1, false);
  EXPECT_THROW(uniformAllowedAction(closed.row(0), 130, rng), std::invalid_argument);
}

// pi(a|x) under the mask, from the policy network.
std::vector<double> policyProbabilities(const ActorCritic& model, const std::vector<float>& x, const ActionMasks& mask) {
  nn::MlpCache cache;
  const Eigen::Map<const nn::Matrix> in(x.data(), static_cast<Eigen::Index>(x.size()), 1);
  nn::Matrix lp;
  maskedLogSoftmax(model.policy().forward(in, cache), &mask, lp);
  std::vector<double> p(static_cast<std::size_t>(lp.rows()));
  for (Eigen::Index a = 0; a < lp.rows(); ++a) p[static_cast<std::size_t>(a)] = std::exp(double{lp(a, 0)});
  return p;
}

TEST(PpoExploration, ActsFromTheMixtureAndReportsItsLogProbability) {
  ActorCriticSpec spec{3, 130, {16}, nn::Activation::Tanh, {}};
  ActorCritic model(spec, 11);
  // Make pi far from uniform, so that the mixture differs from both parts.
  std::mt19937_64 init(5);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (float& v : model.policy().parameters()) v = normal(init);
  const std::vector<float> x = {0.3f, -0.2f, 0.5f};
  const ActionMasks mask = everyThird();
  const std::vector<double> pi = policyProbabilities(model, x, mask);
  const double epsilon = 0.3, uniform = 1.0 / mask.countAllowed(0);
  model.setExploration(static_cast<float>(epsilon));

  std::mt19937_64 rng(9);
  std::vector<int> counts(130, 0);
  const int draws = 200000;
  for (int i = 0; i < draws; ++i) {
    const ActionChoice c = model.act(x, mask.row(0), rng);
    ASSERT_TRUE(mask.allowed(0, c.action)) << "masked action " << c.action;
    const double mixture = (1 - epsilon) * pi[static_cast<std::size_t>(c.action)] + epsilon * uniform;
    ASSERT_NEAR(c.log_prob, std::log(mixture), 1e-4) << "action " << c.action;
    ++counts[static_cast<std::size_t>(c.action)];
  }
  for (int a = 0; a < 130; ++a) {
    if (!mask.allowed(0, a)) continue;
    const double p = (1 - epsilon) * pi[static_cast<std::size_t>(a)] + epsilon * uniform;
    EXPECT_NEAR(counts[static_cast<std::size_t>(a)] / static_cast<double>(draws), p, 4 * std::sqrt(p * (1 - p) / draws) + 1e-4)
        << "action " << a;
  }
  // Greedy acting ignores the exploration.
  const ActionChoice greedy = model.act(x, mask.row(0), rng, true);
  int best = -1;
  for (int a = 0; a < 130; ++a) {
    if (mask.allowed(0, a) && (best < 0 || pi[static_cast<std::size_t>(a)] > pi[static_cast<std::size_t>(best)])) best = a;
  }
  EXPECT_EQ(greedy.action, best);
}

TEST(PpoExploration, ZeroLeavesTheRandomStreamAndTheChoicesAsWithout) {
  ActorCriticSpec spec{3, 25, {16}, nn::Activation::Tanh, {}};
  const ActorCritic plain(spec, 2);
  ActorCritic zero(spec, 2);
  zero.setExploration(0.0f);
  std::mt19937_64 a(4), b(4);
  const std::vector<float> x = {0.1f, 0.2f, -0.3f};
  for (int i = 0; i < 1000; ++i) {
    const ActionChoice p = plain.act(x, {}, a), z = zero.act(x, {}, b);
    ASSERT_EQ(p.action, z.action);
    ASSERT_EQ(p.log_prob, z.log_prob);
  }
  EXPECT_EQ(a(), b());
}

TEST(PpoExploration, EpsilonOutsideZeroToOneIsAnError) {
  ActorCritic model(ActorCriticSpec{3, 25, {16}, nn::Activation::Tanh, {}}, 1);
  EXPECT_THROW(model.setExploration(-0.1f), std::invalid_argument);
  EXPECT_THROW(model.setExploration(1.5f), std::invalid_argument);
  EXPECT_THROW(model.setExploration(std::nanf("")), std::invalid_argument);
  EXPECT_EQ(model.exploration(), 0.0f);
}

}  // namespace
}  // namespace cbtrl::rl
