#include <gtest/gtest.h>

#include <cmath>

#include "cbtrl/rl/gae.h"
#include "cbtrl/rl/masked_categorical.h"
#include "cbtrl/rl/ppo.h"
#include "toy_problems.h"

using namespace cbtrl;
using namespace cbtrl::rl;
using cbtrl::testing::Chain;
using cbtrl::testing::MaskedBandit;

namespace {

// pi(.|x) under a mask (empty: none) as probabilities.
std::vector<float> policyAt(const ActorCritic& model, const std::vector<float>& x, const ActionMasks* mask) {
  nn::MlpCache cache;
  const Eigen::Map<const nn::Matrix> in(x.data(), static_cast<Eigen::Index>(x.size()), 1);
  nn::Matrix lp;
  maskedLogSoftmax(model.policy().forward(in, cache), mask, lp);
  std::vector<float> p(lp.rows());
  for (Eigen::Index a = 0; a < lp.rows(); ++a) p[a] = std::exp(lp(a, 0));
  return p;
}

}  // namespace

TEST(Ppo, ContextualBanditLearnsTheBestAllowedArm) {
  using B = MaskedBandit;
  ActorCriticSpec spec{.observations = B::kContexts, .actions = B::kArms, .hidden = {16, 16}};
  PpoConfig config;
  config.learning_rate = 3e-3f;
  PpoLearner learner(spec, config, 11);
  std::mt19937_64 rng(5);
  for (int iteration = 0; iteration < 40; ++iteration) {
    PpoBatch batch;
    const int n = 256;
    batch.observations.resize(B::kContexts, n);
    batch.masks = ActionMasks(B::kArms, 0);
    for (int i = 0; i < n; ++i) {
      const int context = i % B::kContexts;
      ActionMasks mask(B::kArms, 1);
      for (int a = 0; a < B::kArms; ++a) mask.set(0, a, B::allowed(context, a));
      const auto x = B::observation(context);
      const ActionChoice c = learner.model().act(x, mask.row(0), rng);
      ASSERT_TRUE(B::allowed(context, c.action)) << "a masked arm was pulled";
      const float r = B::reward(context, c.action, rng);
      for (int k = 0; k < B::kContexts; ++k) batch.observations(k, i) = x[k];
      batch.actions.push_back(c.action);
      batch.masks.append(mask.row(0));
      batch.behaviour_log_probs.push_back(c.log_prob);
      batch.values.push_back(c.value);
      batch.advantages.push_back(r - c.value);  // one-step episodes: GAE reduces to r - V
      batch.returns.push_back(r);
    }
    learner.update(batch);
  }
  for (int context = 0; context < B::kContexts; ++context) {
    ActionMasks mask(B::kArms, 1);
    for (int a = 0; a < B::kArms; ++a) mask.set(0, a, B::allowed(context, a));
    const auto p = policyAt(learner.model(), B::observation(context), &mask);
    EXPECT_GT(p[B::kBestAllowed[context]], 0.9f) << "context " << context;
    if (context == 0) {
      EXPECT_EQ(p[B::kMaskedArm], 0.0f);
    }
  }
}

TEST(Ppo, ChainMdpIsSolvedToTheOptimalPolicy) {
  ActorCriticSpec spec{.observations = Chain::kStates, .actions = Chain::kActions, .hidden = {32, 32}};
  PpoConfig config;
  config.learning_rate = 1e-3f;
  PpoLearner learner(spec, config, 3);
  std::mt19937_64 rng(9);
  int state = 0, t = 0;
  for (int iteration = 0; iteration < 30; ++iteration) {
    // 512 steps, split into segments at episode ends for GAE.
    PpoBatch batch;
    batch.masks = ActionMasks(Chain::kActions, 0);
    batch.observations.resize(Chain::kStates, 512);
    std::vector<float> rewards, values;
    std::size_t segment_start = 0;
    auto closeSegment = [&](float bootstrap, bool terminated) {
      const std::size_t len = rewards.size() - segment_start;
      std::vector<float> adv(len), ret(len);
      computeGae(std::span(rewards).subspan(segment_start, len), std::span(values).subspan(segment_start, len), bootstrap,
                 terminated, config.gamma, config.gae_lambda, adv, ret);
      batch.advantages.insert(batch.advantages.end(), adv.begin(), adv.end());
      batch.returns.insert(batch.returns.end(), ret.begin(), ret.end());
      segment_start = rewards.size();
    };
    for (int i = 0; i < 512; ++i) {
      const auto x = Chain::observation(state);
      const ActionChoice c = learner.model().act(x, {}, rng);
      const int next = Chain::next(state, c.action);
      for (int k = 0; k < Chain::kStates; ++k) batch.observations(k, i) = x[k];
      batch.actions.push_back(c.action);
      batch.masks.appendAllAllowed();
      batch.behaviour_log_probs.push_back(c.log_prob);
      batch.values.push_back(c.value);
      rewards.push_back(Chain::reward(next));
      values.push_back(c.value);
      ++t;
      if (Chain::terminal(next)) {
        closeSegment(0, true);
        state = 0, t = 0;
      } else if (t == Chain::kLimit || i == 511) {
        const auto nx = Chain::observation(next);
        const float bootstrap = learner.model().act(nx, {}, rng).value;
        closeSegment(bootstrap, false);
        state = t == Chain::kLimit ? 0 : next;
        if (t == Chain::kLimit) t = 0;
      } else {
        state = next;
      }
    }
    learner.update(batch);
  }
  for (int s = 0; s + 1 < Chain::kStates; ++s) {
    const auto p = policyAt(learner.model(), Chain::observation(s), nullptr);
    EXPECT_GT(p[1], 0.9f) << "state " << s << " should go right";
  }
}

TEST(Ppo, StaleTransitionsAreCorrectedByTheBehaviourRatio) {
  // A batch whose behaviour log-probs are far from the current policy: the ratio is
  // taken against them, so clip_fraction and approx_kl report how stale it is.
  ActorCriticSpec spec{.observations = 2, .actions = 3, .hidden = {8}};
  PpoConfig config;
  config.epochs = 1;
  PpoLearner learner(spec, config, 1);
  PpoBatch batch;
  batch.observations = nn::Matrix::Ones(2, 64);
  batch.masks = ActionMasks(3, 64);
  for (int i = 0; i < 64; ++i) {
    batch.actions.push_back(i % 3);
    batch.behaviour_log_probs.push_back(std::log(i % 2 ? 0.9f : 0.05f));  // an old, very different policy
    batch.advantages.push_back(i % 2 ? 1.0f : -1.0f);
    batch.returns.push_back(0.0f);
    batch.values.push_back(0.0f);
  }
  const PpoStats s = learner.update(batch);
  EXPECT_GT(s.clip_fraction, 0.9f);
  EXPECT_GT(s.approx_kl, 0.3f);
}

TEST(Ppo, BadBatchesAreNamedErrors) {
  PpoLearner learner(ActorCriticSpec{.observations = 2, .actions = 3, .hidden = {4}}, PpoConfig{}, 1);
  PpoBatch batch;
  batch.observations = nn::Matrix::Zero(2, 2);
  batch.masks = ActionMasks(3, 2);
  batch.masks.set(1, 2, false);
  batch.actions = {0, 2};
  batch.behaviour_log_probs = {-1, -1};
  batch.advantages = {0, 0};
  batch.returns = {0, 0};
  batch.values = {0, 0};
  try {
    learner.update(batch);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample 1 took action 2, which its mask forbids"), std::string::npos) << e.what();
  }
  batch.actions = {0, 1};
  batch.advantages = {0, std::nanf("")};
  EXPECT_THROW(learner.update(batch), std::invalid_argument);
  batch.advantages = {0};
  EXPECT_THROW(learner.update(batch), std::invalid_argument);
}
