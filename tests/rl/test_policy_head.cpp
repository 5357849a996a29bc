// The flat and the factored policy heads (core/rl/policy_head.h): the factored
// head is the flat masked categorical whose logits are the sums of the factors'
// levels, restricted exactly to the allowed joint actions.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "cbtrl/rl/action_masks.h"
#include "cbtrl/rl/policy_head.h"
#include "cbtrl/rl/ppo_losses.h"

namespace cbtrl::rl {
namespace {

std::vector<float> randomOutputs(int n, std::uint64_t seed, float scale = 1.5f) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.0f, scale);
  std::vector<float> z(n);
  for (float& v : z) v = normal(rng);
  return z;
}

// The flat logits of a factored head: L(b) = sum_d z_d(b_d).
std::vector<float> jointLogits(const ActionFactors& f, const std::vector<float>& z) {
  std::vector<float> joint(f.actions());
  for (int b = 0; b < f.actions(); ++b) {
    float s = 0;
    for (int d = 0; d < f.factors(); ++d) s += z[f.offset(d) + f.level(b, d)];
    joint[b] = s;
  }
  return joint;
}

// A mask that is not a product of per-factor sets: action b is allowed when the
// sum of its levels is even, or it is action `keep`.
std::vector<std::uint64_t> parityMask(const ActionFactors& f, int keep) {
  ActionMasks m(f.actions(), 1, false);
  for (int b = 0; b < f.actions(); ++b) {
    int s = 0;
    for (int d = 0; d < f.factors(); ++d) s += f.level(b, d);
    if (s % 2 == 0 || b == keep) m.set(0, b, true);
  }
  return {m.row(0).begin(), m.row(0).end()};
}

// A product mask: factor 0 may not take level 0.
std::vector<std::uint64_t> productMask(const ActionFactors& f) {
  ActionMasks m(f.actions(), 1, true);
  for (int b = 0; b < f.actions(); ++b) {
    if (f.level(b, 0) == 0) m.set(0, b, false);
  }
  return {m.row(0).begin(), m.row(0).end()};
}

bool allowed(const std::vector<std::uint64_t>& mask, int b) { return mask.empty() || ((mask[b >> 6] >> (b & 63)) & 1U); }

struct MaskCase {
  const char* name;
  std::vector<std::uint64_t> mask;
};

std::vector<MaskCase> maskCases(const ActionFactors& f) {
  return {{"all allowed", {}}, {"product", productMask(f)}, {"not a product", parityMask(f, 1)}};
}

TEST(ActionFactors, DecodeMixedRadixWithTheFirstFactorFastestAndExpandSums) {
  const ActionFactors f({5, 5, 5, 5, 5, 2});
  EXPECT_EQ(f.actions(), 6250);
  EXPECT_EQ(f.outputs(), 27);
  EXPECT_EQ(f.describe(), "5x5x5x5x5x2");
  // The warehouse's a = l + 5 r + 25 p + 125 y + 625 e + 3125 s.
  const int a = 3 + 5 * 1 + 25 * 4 + 125 * 0 + 625 * 2 + 3125 * 1;
  const int expected[] = {3, 1, 4, 0, 2, 1};
  for (int d = 0; d < 6; ++d) EXPECT_EQ(f.level(a, d), expected[d]);
  const std::vector<float> z = randomOutputs(27, 5);
  std::vector<float> joint(6250);
  f.expandSum(z, joint);
  const std::vector<float> brute = jointLogits(f, z);
  for (int b = 0; b < 6250; ++b) ASSERT_NEAR(joint[b], brute[b], 1e-5f) << b;
  EXPECT_THROW(ActionFactors({5, 1}), std::invalid_argument);
  EXPECT_THROW(ActionFactors({}), std::invalid_argument);
}

TEST(FactoredHead, EqualsTheFlatMaskedCategoricalOfTheSummedLogits) {
  const ActionFactors f({3, 4, 2, 5});
  auto factored = makeFactoredHead(f);
  auto flat = makeFlatHead(f.actions());
  const std::vector<float> z = randomOutputs(f.outputs(), 11);
  const std::vector<float> logits = jointLogits(f, z);
  for (const MaskCase& c : maskCases(f)) {
    SCOPED_TRACE(c.name);
    for (int b = 0; b < f.actions(); ++b) {
      if (!allowed(c.mask, b)) continue;
      const HeadTerms ft = factored->evaluate(z, c.mask, b);
      const HeadTerms lt = flat->evaluate(logits, c.mask, b);
      ASSERT_NEAR(ft.log_prob, lt.log_prob, 1e-5f) << b;
      ASSERT_NEAR(ft.entropy, lt.entropy, 1e-5f) << b;
      // The gradient through the sum: dz_d(k) = sum over the b' with b'_d = k of dL(b').
      std::vector<float> dz(f.outputs(), 0.0f), dl(f.actions(), 0.0f);
      factored->addGradient(0.7f, -0.3f, dz);
      flat->addGradient(0.7f, -0.3f, dl);
      std::vector<float> chained(f.outputs(), 0.0f);
      for (int j = 0; j < f.actions(); ++j) {
        for (int d = 0; d < f.factors(); ++d) chained[f.offset(d) + f.level(j, d)] += dl[j];
      }
      for (int k = 0; k < f.outputs(); ++k) ASSERT_NEAR(dz[k], chained[k], 1e-5f) << "action " << b << " output " << k;
    }
    std::mt19937_64 rng(1);
    EXPECT_EQ(factored->choose(z, c.mask, rng, true).action, flat->choose(logits, c.mask, rng, true).action);
  }
}

TEST(FactoredHead, GradientsMatchCentralDifferencesOnEveryPath) {
  const ActionFactors f({3, 2, 4});
  auto head = makeFactoredHead(f);
  const std::vector<float> z0 = randomOutputs(f.outputs(), 7);
  const float c_log_prob = 1.3f, c_entropy = 0.6f;
  for (const MaskCase& c : maskCases(f)) {
    SCOPED_TRACE(c.name);
    for (int a = 0; a < f.actions(); ++a) {
      if (!allowed(c.mask, a)) continue;
      auto objective = [&](const std::vector<float>& z) {
        const HeadTerms t = head->evaluate(z, c.mask, a);
        return static_cast<double>(c_log_prob) * t.log_prob + static_cast<double>(c_entropy) * t.entropy;
      };
      head->evaluate(z0, c.mask, a);
      std::vector<float> grad(f.outputs(), 0.0f);
      head->addGradient(c_log_prob, c_entropy, grad);
      for (int k = 0; k < f.outputs(); ++k) {
        std::vector<float> up = z0, down = z0;
        const float h = 1e-2f;
        up[k] += h;
        down[k] -= h;
        const double numeric = (objective(up) - objective(down)) / (2.0 * h);
        ASSERT_NEAR(grad[k], numeric, 2e-3) << "action " << a << " output " << k;
      }
    }
  }
}

TEST(FactoredHead, NeverSamplesAMaskedJointActionAndSamplesTheRestInProportion) {
  const ActionFactors f({5, 5, 2});
  auto head = makeFactoredHead(f);
  auto flat = makeFlatHead(f.actions());
  const std::vector<float> z = randomOutputs(f.outputs(), 3, 1.0f);
  const std::vector<std::uint64_t> mask = parityMask(f, 7);
  std::vector<long> counts(f.actions(), 0);
  std::mt19937_64 rng(42);
  const long draws = 1'000'000;
  for (long i = 0; i < draws; ++i) {
    const HeadChoice c = head->choose(z, mask, rng, false);
    ++counts[c.action];
  }
  const std::vector<float> logits = jointLogits(f, z);
  for (int b = 0; b < f.actions(); ++b) {
    if (!allowed(mask, b)) {
      EXPECT_EQ(counts[b], 0) << "masked action " << b << " was sampled";
      continue;
    }
    const double p = std::exp(flat->evaluate(logits, mask, b).log_prob);
    const double sd = std::sqrt(p * (1 - p) / static_cast<double>(draws));
    EXPECT_NEAR(static_cast<double>(counts[b]) / draws, p, 5 * sd + 1e-6) << b;
  }
}

TEST(FactoredHead, NeverSamplesAMaskedActionOfTheWarehouseSpace) {
  const ActionFactors f({5, 5, 5, 5, 5, 2});
  auto head = makeFactoredHead(f);
  const std::vector<float> z = randomOutputs(f.outputs(), 9, 2.0f);
  const std::vector<std::uint64_t> mask = parityMask(f, 1562);
  std::mt19937_64 rng(5);
  for (int i = 0; i < 20000; ++i) {
    const HeadChoice c = head->choose(z, mask, rng, false);
    ASSERT_TRUE(allowed(mask, c.action)) << c.action;
    ASSERT_NEAR(c.log_prob, head->evaluate(z, mask, c.action).log_prob, 1e-5f);
  }
}

TEST(FactoredHead, AllowsExactlyANonProductSetWhereMaskingEachFactorWouldNot) {
  // Two binary factors; only (0,0) and (1,1) are allowed. Each factor's own
  // levels all occur in the allowed set, so masking per factor would allow (0,1)
  // and (1,0) too. The restricted product: p(0,0) = e^(z0+z2) / (e^(z0+z2) + e^(z1+z3)).
  const ActionFactors f({2, 2});
  auto head = makeFactoredHead(f);
  const std::vector<float> z = {0.3f, -0.5f, 1.1f, 0.2f};  // factor 0 levels 0,1; factor 1 levels 0,1
  ActionMasks m(4, 1, false);
  m.set(0, 0, true);  // (0,0)
  m.set(0, 3, true);  // (1,1)
  const std::vector<std::uint64_t> mask(m.row(0).begin(), m.row(0).end());
  const double a = std::exp(0.3 + 1.1), b = std::exp(-0.5 + 0.2);
  EXPECT_NEAR(std::exp(head->evaluate(z, mask, 0).log_prob), a / (a + b), 1e-6);
  EXPECT_NEAR(std::exp(head->evaluate(z, mask, 3).log_prob), b / (a + b), 1e-6);
  const double pa = a / (a + b), pb = b / (a + b);
  EXPECT_NEAR(head->evaluate(z, mask, 0).entropy, -(pa * std::log(pa) + pb * std::log(pb)), 1e-6);
  EXPECT_THROW(head->evaluate(z, mask, 1), std::invalid_argument);  // (1,0) is masked
  std::mt19937_64 rng(3);
  EXPECT_EQ(head->choose(z, mask, rng, true).action, 0);
  for (int i = 0; i < 1000; ++i) {
    const int c = head->choose(z, mask, rng, false).action;
    ASSERT_TRUE(c == 0 || c == 3) << c;
  }
}

TEST(FactoredHead, StaysExactWhenEveryAllowedActionIsFarLessLikelyThanTheMaskedOnes) {
  // The allowed set's logits are ~200 below the best joint logit: weights taken
  // relative to the sum of the factors' maxima would all underflow.
  const ActionFactors f({4, 4});
  auto head = makeFactoredHead(f);
  const std::vector<float> z = {100, 0, 0, -1, 100, 0, -2, 0};
  ActionMasks m(16, 1, false);
  m.set(0, 1 + 4 * 2, true);  // levels (1, 2): logit -2
  m.set(0, 3 + 4 * 3, true);  // levels (3, 3): logit -1
  const std::vector<std::uint64_t> mask(m.row(0).begin(), m.row(0).end());
  const double p = std::exp(-2.0) / (std::exp(-2.0) + std::exp(-1.0));
  EXPECT_NEAR(std::exp(head->evaluate(z, mask, 9).log_prob), p, 1e-6);
  EXPECT_NEAR(std::exp(head->evaluate(z, mask, 15).log_prob), 1 - p, 1e-6);
  std::mt19937_64 rng(1);
  EXPECT_EQ(head->choose(z, mask, rng, true).action, 15);
}

TEST(FactoredHead, BadInputIsANamedError) {
  const ActionFactors f({3, 2});
  auto head = makeFactoredHead(f);
  const std::vector<float> z(5, 0.0f);
  const std::vector<std::uint64_t> nothing = {0};
  std::mt19937_64 rng(1);
  auto message = [](auto&& call) {
    try {
      call();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { head->evaluate(std::vector<float>(4, 0.0f), {}, 0); }).find("4 outputs, expected 5"),
            std::string::npos);
  EXPECT_NE(message([&] { head->evaluate(z, nothing, 0); }).find("allows no action"), std::string::npos);
  EXPECT_NE(message([&] { head->choose(z, nothing, rng, false); }).find("allows no action"), std::string::npos);
  EXPECT_NE(message([&] { head->evaluate(z, {}, 6); }).find("outside [0, 6)"), std::string::npos);
  std::vector<float> nan = z;
  nan[2] = std::nanf("");
  EXPECT_NE(message([&] { head->evaluate(nan, {}, 0); }).find("not finite"), std::string::npos);
  EXPECT_NE(message([&] {
              makePolicyHead(6250, {5, 5, 5, 5, 5});
            }).find("make 3125 joint actions, the environment has 6250"),
            std::string::npos);
  EXPECT_EQ(makePolicyHead(6, {})->describe(), "flat 6");
  EXPECT_EQ(makePolicyHead(6, {3, 2})->describe(), "factored 3x2");
}

TEST(PpoLosses, TheFactoredPolicyGradientMatchesFiniteDifferencesUnderMasks) {
  const ActionFactors f({3, 2, 4});
  auto head = makeFactoredHead(f);
  const int batch = 4;
  nn::Matrix outputs(f.outputs(), batch);
  const std::vector<float> z = randomOutputs(f.outputs() * batch, 21);
  std::copy(z.begin(), z.end(), outputs.data());
  ActionMasks masks(f.actions(), 0);
  masks.appendAllAllowed();
  masks.append(parityMask(f, 3));
  masks.append(productMask(f));
  masks.append(parityMask(f, 5));
  const std::vector<int> taken = {7, 3, 1, 5};
  const std::vector<float> adv = {1.0f, -0.7f, 0.4f, 2.0f};
  std::vector<float> behaviour(batch);
  const float shift[] = {0.05f, -0.4f, 0.3f, 0.0f};
  for (int j = 0; j < batch; ++j) {
    const std::span<const float> col(outputs.col(j).data(), static_cast<std::size_t>(f.outputs()));
    behaviour[j] = head->evaluate(col, masks.row(j), taken[j]).log_prob + shift[j];
  }
  for (const float ent_coef : {0.0f, 0.1f}) {
    nn::Matrix grad, unused;
    policyLoss(outputs, *head, masks, taken, behaviour, adv, 0.2f, ent_coef, grad);
    for (int j = 0; j < batch; ++j) {
      for (int k = 0; k < f.outputs(); ++k) {
        const float eps = 1e-3f;
        nn::Matrix up = outputs, down = outputs;
        up(k, j) += eps;
        down(k, j) -= eps;
        const double numeric = (policyLoss(up, *head, masks, taken, behaviour, adv, 0.2f, ent_coef, unused) -
                                policyLoss(down, *head, masks, taken, behaviour, adv, 0.2f, ent_coef, unused)) /
                               (2.0 * eps);
        EXPECT_NEAR(grad(k, j), numeric, 2e-3) << "output " << k << " of sample " << j;
      }
    }
  }
}

}  // namespace
}  // namespace cbtrl::rl
