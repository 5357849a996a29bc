// The factored policy head (policy_head.h). Two paths give the same distribution:
// - a mask that allows every action: the product of one softmax per factor,
//   O(sum of the factors' sizes) a sample;
// - any other mask: the joint logits L(b) = sum_d z_d(b_d) of every joint action,
//   restricted to the allowed ones and normalised over them, O(joint actions).
// With P_d(k) the probability that factor d takes level k under the restricted
// distribution p:
//   d log p(a) / d z_d(k) = [a_d = k] - P_d(k)
//   H = log Z - E_p[L],  E_p[L] = sum_d sum_k P_d(k) z_d(k)
//   d H / d z_d(k) = E_p[L] P_d(k) - T_d(k),  T_d(k) = sum_{b: b_d = k} p(b) L(b)
// (from dH/dL(b) = -p(b) (log p(b) + H), summed over the b with b_d = k).

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "cbtrl/rl/policy_head.h"

namespace cbtrl::rl {

namespace {

constexpr float kExpFloor = -80.0f;  // exp(-80) = 1.8e-35: a normal float (denormals are slow)
// Below this the floored terms could matter: the weights are made again relative
// to the largest allowed logit instead of the sum of the factors' maxima.
constexpr float kSmallestSum = 1e-25f;

class FactoredHead final : public PolicyHead {
 public:
  explicit FactoredHead(ActionFactors factors)
      : f_(std::move(factors)),
        z_(f_.outputs()),
        factor_log_probs_(f_.outputs()),
        factor_entropies_(f_.factors()),
        joint_(f_.actions()),
        weights_(f_.actions()),
        allowed_(f_.actions()),
        scratch_(f_.actions()),
        rows_(f_.actions()),
        marginals_(f_.outputs()),
        weighted_marginals_(f_.outputs()) {}

  int actions() const override { return f_.actions(); }
  int outputs() const override { return f_.outputs(); }
  std::string describe() const override { return "factored " + f_.describe(); }

  HeadTerms evaluate(std::span<const float> outputs, std::span<const std::uint64_t> mask, int action) override {
    load(outputs, mask);
    if (action < 0 || action >= f_.actions()) {
      throw std::invalid_argument("factored policy head: action " + std::to_string(action) + " outside [0, " +
                                  std::to_string(f_.actions()) + ")");
    }
    action_ = action;
    if (factorised_) {
      factoriseSoftmax();
      float log_prob = 0, entropy = 0;
      for (int d = 0; d < f_.factors(); ++d) {
        log_prob += factor_log_probs_[f_.offset(d) + f_.level(action, d)];
        entropy += factor_entropies_[d];
      }
      return {log_prob, entropy};
    }
    if (allowed_[action] == 0.0f) {
      throw std::invalid_argument("factored policy head: action " + std::to_string(action) + " is masked");
    }
    jointWeights();
    marginalise(weights_, marginals_);  // weights_ holds p here
    expected_logit_ = marginals_.dot(z_);
    return {joint_[action] - log_z_, log_z_ - expected_logit_};
  }

  void addGradient(float c_log_prob, float c_entropy, std::span<float> d_outputs) override {
    if (static_cast<int>(d_outputs.size()) != f_.outputs()) {
      throw std::invalid_argument("factored policy head: the gradient needs " + std::to_string(f_.outputs()) + " values");
    }
    Eigen::Map<Eigen::VectorXf> d(d_outputs.data(), f_.outputs());
    if (factorised_) {
      for (int d_i = 0; d_i < f_.factors(); ++d_i) {
        const int off = f_.offset(d_i), n = f_.size(d_i);
        const auto lp = factor_log_probs_.segment(off, n).array();
        const auto p = lp.max(kExpFloor).exp();  // an expression: no allocation in the hot path
        d.segment(off, n).array() -= p * (c_log_prob + c_entropy * (lp + factor_entropies_[d_i]));
        d[off + f_.level(action_, d_i)] += c_log_prob;
      }
      return;
    }
    d -= c_log_prob * marginals_;
    for (int d_i = 0; d_i < f_.factors(); ++d_i) d[f_.offset(d_i) + f_.level(action_, d_i)] += c_log_prob;
    if (c_entropy != 0) {
      scratch_ = weights_.cwiseProduct(joint_);
      marginalise(scratch_, weighted_marginals_);
      d += c_entropy * (expected_logit_ * marginals_ - weighted_marginals_);
    }
  }

  HeadChoice choose(std::span<const float> outputs, std::span<const std::uint64_t> mask, std::mt19937_64& rng,
                    bool greedy) override {
    load(outputs, mask);
    if (factorised_) {
      factoriseSoftmax();
      HeadChoice c;
      std::uniform_real_distribution<float> unit(0.0f, 1.0f);
      for (int d = 0; d < f_.factors(); ++d) {
        const int off = f_.offset(d), n = f_.size(d);
        int k = 0;
        if (greedy) {
          factor_log_probs_.segment(off, n).maxCoeff(&k);  // the first maximum
        } else {
          const float u = unit(rng);
          float cumulative = 0;
          for (k = 0; k < n - 1; ++k) {
            cumulative += std::exp(factor_log_probs_[off + k]);
            if (u < cumulative) break;
          }
        }
        c.action += k * f_.stride(d);
        c.log_prob += factor_log_probs_[off + k];
      }
      return c;
    }
    jointWeights();
    int best = -1;
    if (greedy) {
      for (int b = 0; b < f_.actions(); ++b) {
        if (allowed_[b] != 0.0f && (best < 0 || joint_[b] > joint_[best])) best = b;
      }
    } else {
      const float u = std::uniform_real_distribution<float>(0.0f, 1.0f)(rng);
      float cumulative = 0;
      for (int b = 0; b < f_.actions(); ++b) {
        if (allowed_[b] == 0.0f) continue;
        best = b;
        cumulative += weights_[b];
        if (u < cumulative) break;
      }  // rounding that leaves u above the total takes the last allowed action
    }
    return {best, joint_[best] - log_z_};
  }

  std::unique_ptr<PolicyHead> clone() const override { return std::make_unique<FactoredHead>(f_); }

 private:
  // Copies the outputs and reads the mask: all allowed (the factorised path) or
  // one 0/1 weight per joint action.
  void load(std::span<const float> outputs, std::span<const std::uint64_t> mask) {
    if (static_cast<int>(outputs.size()) != f_.outputs()) {
      throw std::invalid_argument("factored policy head " + f_.describe() + ": " + std::to_string(outputs.size()) +
                                  " outputs, expected " + std::to_string(f_.outputs()));
    }
    z_ = Eigen::Map<const Eigen::VectorXf>(outputs.data(), f_.outputs());
    if (!std::isfinite(z_.sum())) throw std::invalid_argument("factored policy head: an output is not finite");
    const int actions = f_.actions();
    const std::size_t words = (static_cast<std::size_t>(actions) + 63) / 64;
    if (!mask.empty() && mask.size() != words) {
      throw std::invalid_argument("factored policy head: a mask of " + std::to_string(mask.size()) + " words, expected " +
                                  std::to_string(words));
    }
    factorised_ = true;
    std::uint64_t any = 0;
    for (std::size_t w = 0; w < mask.size(); ++w) {
      const int in_word = std::min(64, actions - static_cast<int>(w * 64));
      const std::uint64_t full = in_word == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << in_word) - 1;
      const std::uint64_t bits = mask[w] & full;
      any |= bits;
      if (bits != full) factorised_ = false;
    }
    if (mask.empty()) return;
    if (any == 0) throw std::invalid_argument("factored policy head: the mask allows no action");
    if (factorised_) return;
    float* out = allowed_.data();
    for (std::size_t w = 0; w < words; ++w) {
      const std::uint64_t bits = mask[w];
      const int in_word = std::min(64, actions - static_cast<int>(w * 64));
      for (int j = 0; j < in_word; ++j) out[w * 64 + j] = static_cast<float>((bits >> j) & 1U);
    }
  }

  void factoriseSoftmax() {
    for (int d = 0; d < f_.factors(); ++d) {
      const int off = f_.offset(d), n = f_.size(d);
      const auto z = z_.segment(off, n).array();
      const float top = z.maxCoeff();
      const float lse = top + std::log((z - top).exp().sum());
      auto lp = factor_log_probs_.segment(off, n).array();
      lp = z - lse;
      factor_entropies_[d] = -(lp.max(kExpFloor).exp() * lp).sum();
    }
  }

  // joint_ = L, weights_ = p over the allowed set (0 elsewhere), log_z_.
  void jointWeights() {
    f_.expandSum(std::span<const float>(z_.data(), static_cast<std::size_t>(z_.size())),
                 std::span<float>(joint_.data(), static_cast<std::size_t>(joint_.size())));
    float top = 0;
    for (int d = 0; d < f_.factors(); ++d) top += z_.segment(f_.offset(d), f_.size(d)).maxCoeff();
    float sum = weigh(top);
    if (sum < kSmallestSum) {
      top = -std::numeric_limits<float>::infinity();
      for (int b = 0; b < f_.actions(); ++b) {
        if (allowed_[b] != 0.0f) top = std::max(top, joint_[b]);
      }
      sum = weigh(top);
    }
    log_z_ = top + std::log(sum);
    weights_ /= sum;
  }

  float weigh(float top) {
    // Clamped to [floor, 0]: the allowed logits never exceed `top`; masked ones may
    // (exp would overflow), and they are multiplied by 0.
    weights_ = (joint_.array() - top).max(kExpFloor).min(0.0f).exp() * allowed_.array();
    return weights_.sum();
  }

  // out[offset(d) + k] = sum of v over the joint actions whose factor d is at level k.
  void marginalise(const Eigen::VectorXf& v, Eigen::VectorXf& out) {
    for (int d = 0; d < f_.factors(); ++d) {
      const int inner = f_.stride(d), n = f_.size(d), outer = f_.actions() / (inner * n);
      const Eigen::Map<const Eigen::MatrixXf> blocks(v.data(), inner * n, outer);
      auto rows = rows_.head(inner * n);
      rows = blocks.rowwise().sum();
      const Eigen::Map<const Eigen::MatrixXf> levels(rows.data(), inner, n);
      out.segment(f_.offset(d), n) = levels.colwise().sum().transpose();
    }
  }

  ActionFactors f_;
  Eigen::VectorXf z_;
  bool factorised_ = true;
  int action_ = 0;
  // The factorised path.
  Eigen::VectorXf factor_log_probs_;
  std::vector<float> factor_entropies_;
  // The joint path.
  Eigen::VectorXf joint_, weights_, allowed_, scratch_, rows_, marginals_, weighted_marginals_;
  float log_z_ = 0, expected_logit_ = 0;
};

}  // namespace

std::unique_ptr<PolicyHead> makeFactoredHead(const ActionFactors& factors) { return std::make_unique<FactoredHead>(factors); }

}  // namespace cbtrl::rl
