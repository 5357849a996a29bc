#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cbtrl/rl/gae.h"
#include "cbtrl/rl/masked_categorical.h"
#include "cbtrl/rl/ppo_losses.h"
#include "cbtrl/rl/schedule.h"

using namespace cbtrl;
using namespace cbtrl::rl;

namespace {
ActionMasks maskOf(int actions, std::initializer_list<int> forbidden, int count = 1) {
  ActionMasks m(actions, count);
  for (int b = 0; b < count; ++b) {
    for (int a : forbidden) m.set(b, a, false);
  }
  return m;
}
}  // namespace

TEST(MaskedCategorical, ProbabilitiesEntropyAndKlMatchAHandComputation) {
  // logits (1, 2, 3, 0), action 2 masked: p = e^z / (e + e^2 + 1) over {0, 1, 3}.
  nn::Matrix logits(4, 1);
  logits << 1, 2, 3, 0;
  const ActionMasks mask = maskOf(4, {2});
  nn::Matrix lp;
  maskedLogSoftmax(logits, &mask, lp);
  EXPECT_NEAR(std::exp(lp(0, 0)), 0.2447285, 1e-6);
  EXPECT_NEAR(std::exp(lp(1, 0)), 0.6652410, 1e-6);
  EXPECT_NEAR(std::exp(lp(3, 0)), 0.0900306, 1e-6);
  EXPECT_EQ(lp(2, 0), -std::numeric_limits<float>::infinity());
  EXPECT_NEAR(entropy(lp.col(0)), 0.8323956, 1e-6);
  // KL to the uniform distribution over the same allowed set: ln 3 - H.
  nn::Matrix other(4, 1);
  other << 0, 0, 5, 0;
  nn::Matrix lq;
  maskedLogSoftmax(other, &mask, lq);
  EXPECT_NEAR(klDivergence(lp.col(0), lq.col(0)), 0.2662167, 1e-6);
  EXPECT_NEAR(klDivergence(lp.col(0), lp.col(0)), 0.0, 1e-7);
}

TEST(MaskedCategorical, MaskedActionsAreNeverSampledOrChosen) {
  nn::Matrix logits(5, 1);
  logits << 0, 10, 0, 0, 0;  // the favourite is masked
  const ActionMasks mask = maskOf(5, {1, 3});
  nn::Matrix lp;
  maskedLogSoftmax(logits, &mask, lp);
  std::mt19937_64 rng(1);
  int counts[5] = {};
  for (int i = 0; i < 30000; ++i) ++counts[sampleAction(lp.col(0), rng)];
  EXPECT_EQ(counts[1], 0);
  EXPECT_EQ(counts[3], 0);
  for (int a : {0, 2, 4}) EXPECT_NEAR(counts[a] / 30000.0, 1.0 / 3, 0.02);
  EXPECT_NE(greedyAction(lp.col(0)), 1);
}

TEST(MaskedCategorical, AMaskAllowingNothingIsAnError) {
  nn::Matrix logits = nn::Matrix::Zero(3, 2);
  ActionMasks mask(3, 2);
  mask.setAll(1, false);
  nn::Matrix lp;
  try {
    maskedLogSoftmax(logits, &mask, lp);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample 1 allows no action"), std::string::npos);
  }
}

TEST(PpoLosses, PolicyGradientMatchesFiniteDifferencesAndIsZeroAtMaskedLogits) {
  const int actions = 6, batch = 5;
  std::mt19937_64 rng(3);
  std::normal_distribution<float> n(0.0f, 1.0f);
  nn::Matrix logits(actions, batch);
  for (int i = 0; i < logits.size(); ++i) logits.data()[i] = n(rng);
  logits(4, 0) = 50.0f;  // a huge masked logit must not matter
  ActionMasks masks(actions, batch);
  masks.set(0, 4, false);
  masks.set(1, 0, false);
  masks.set(1, 5, false);
  masks.set(3, 2, false);
  const std::vector<int> taken = {1, 2, 0, 5, 3};
  const std::vector<float> adv = {1.0f, -0.5f, 2.0f, -1.5f, 0.3f};
  // Behaviour log-probs chosen so that some ratios fall outside [0.8, 1.2].
  std::vector<float> behaviour(batch);
  nn::Matrix lp;
  maskedLogSoftmax(logits, &masks, lp);
  const float shift[] = {0.05f, -0.4f, 0.4f, 0.0f, -0.1f};
  for (int b = 0; b < batch; ++b) behaviour[b] = lp(taken[b], b) + shift[b];

  auto head = makeFlatHead(actions);
  for (const float ent_coef : {0.0f, 0.05f}) {
    nn::Matrix grad;
    policyLoss(logits, *head, masks, taken, behaviour, adv, 0.2f, ent_coef, grad);
    for (int b = 0; b < batch; ++b) {
      for (int a = 0; a < actions; ++a) {
        if (!masks.allowed(b, a)) {
          EXPECT_EQ(grad(a, b), 0.0f) << "masked logit (" << a << "," << b << ") must get exactly 0";
          continue;
        }
        const float eps = 1e-3f;
        nn::Matrix up = logits, down = logits, unused;
        up(a, b) += eps;
        down(a, b) -= eps;
        const double numeric = (policyLoss(up, *head, masks, taken, behaviour, adv, 0.2f, ent_coef, unused) -
                                policyLoss(down, *head, masks, taken, behaviour, adv, 0.2f, ent_coef, unused)) /
                               (2.0 * eps);
        EXPECT_NEAR(grad(a, b), numeric, 2e-3) << "logit (" << a << "," << b << ")";
      }
    }
  }
}

TEST(PpoLosses, ValueGradientMatchesFiniteDifferences) {
  nn::Matrix v(1, 4);
  v << 0.5f, -0.3f, 1.2f, 0.0f;
  const std::vector<float> ret = {1.0f, -1.0f, 0.0f, 0.05f};
  const std::vector<float> old = {0.45f, 0.3f, 1.0f, -0.5f};
  for (const float clip : {0.0f, 0.2f}) {
    nn::Matrix grad, unused;
    valueLoss(v, ret, old, clip, grad);
    for (int j = 0; j < 4; ++j) {
      nn::Matrix up = v, down = v;
      up(0, j) += 1e-3f;
      down(0, j) -= 1e-3f;
      const double numeric = (valueLoss(up, ret, old, clip, unused) - valueLoss(down, ret, old, clip, unused)) / 2e-3;
      EXPECT_NEAR(grad(0, j), numeric, 1e-3) << "clip " << clip << " sample " << j;
    }
  }
}

TEST(Gae, MatchesAHandComputation) {
  const std::vector<float> r = {1, 0, 2}, v = {0.5f, 0.4f, 0.3f};
  std::vector<float> adv(3), ret(3);
  computeGae(r, v, 0.2f, false, 0.9f, 0.8f, adv, ret);
  EXPECT_NEAR(adv[2], 1.88f, 1e-5);
  EXPECT_NEAR(adv[1], 1.2236f, 1e-5);
  EXPECT_NEAR(adv[0], 1.740992f, 1e-5);
  EXPECT_NEAR(ret[0], 1.740992f + 0.5f, 1e-5);
  computeGae(r, v, 0.2f, true, 0.9f, 0.8f, adv, ret);  // terminated: no bootstrap
  EXPECT_NEAR(adv[2], 1.7f, 1e-5);
  EXPECT_NEAR(adv[0], 1.64768f, 1e-5);
}

TEST(Schedules, LinearAndDiscountAnnealing) {
  EXPECT_FLOAT_EQ(linearSchedule(1.0f, 0.05f, 0.05f, 0.1f), 0.525f);
  EXPECT_FLOAT_EQ(linearSchedule(1.0f, 0.05f, 0.5f, 0.1f), 0.05f);
  EXPECT_NEAR(discountAnnealing(0.9f, 0.999f, 0.0f), 0.9f, 1e-6);
  EXPECT_NEAR(discountAnnealing(0.9f, 0.999f, 0.5f), 0.99f, 1e-5);  // 1 - gamma: 0.1 -> 0.01 -> 0.001
  EXPECT_NEAR(discountAnnealing(0.9f, 0.999f, 2.0f), 0.999f, 1e-6);
}
