#include "cbtrl/rl/ppo_losses.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <string>

namespace cbtrl::rl {

float policyLoss(const nn::ConstMatrixRef& outputs, PolicyHead& head, const ActionMasks& masks, std::span<const int> actions,
                 std::span<const float> behaviour_log_probs, std::span<const float> advantages, float clip, float entropy_coef,
                 nn::Matrix& d_outputs, PolicyLossTerms* terms) {
  const auto m = static_cast<Eigen::Index>(actions.size());
  if (outputs.cols() != m || static_cast<Eigen::Index>(behaviour_log_probs.size()) != m ||
      static_cast<Eigen::Index>(advantages.size()) != m || masks.size() != m) {
    throw std::invalid_argument("policyLoss: outputs, masks, actions, log-probabilities and advantages differ in size");
  }
  if (outputs.rows() != head.outputs() || masks.actions() != head.actions()) {
    throw std::invalid_argument("policyLoss: " + std::to_string(outputs.rows()) + " outputs and masks over " +
                                std::to_string(masks.actions()) + " actions for a " + head.describe() + " head");
  }
  d_outputs.setZero(outputs.rows(), m);
  const auto rows = static_cast<std::size_t>(outputs.rows());
  const float inv_m = 1.0f / static_cast<float>(m);
  PolicyLossTerms t;
  for (Eigen::Index j = 0; j < m; ++j) {
    const HeadTerms h =
        head.evaluate(std::span<const float>(outputs.col(j).data(), rows), masks.row(static_cast<int>(j)), actions[j]);
    const float log_ratio = h.log_prob - behaviour_log_probs[j];
    const float ratio = std::exp(log_ratio);
    const float unclipped = -advantages[j] * ratio;
    const float clipped = -advantages[j] * std::clamp(ratio, 1 - clip, 1 + clip);
    t.surrogate += std::max(unclipped, clipped) * inv_m;
    // The clipped term can only exceed the unclipped one where the ratio is
    // clamped, and there its gradient is 0.
    const float c_log_prob = unclipped >= clipped ? -advantages[j] * ratio * inv_m : 0.0f;
    head.addGradient(c_log_prob, -entropy_coef * inv_m, std::span<float>(d_outputs.col(j).data(), rows));
    t.entropy += h.entropy * inv_m;
    t.approx_kl += ((ratio - 1) - log_ratio) * inv_m;
    t.clip_fraction += (std::abs(ratio - 1) > clip ? 1.0f : 0.0f) * inv_m;
  }
  if (terms) *terms = t;
  return t.surrogate - entropy_coef * t.entropy;
}

float valueLoss(const nn::ConstMatrixRef& values, std::span<const float> returns, std::span<const float> old_values, float clip,
                nn::Matrix& d_values) {
  const auto m = static_cast<Eigen::Index>(returns.size());
  if (values.rows() != 1 || values.cols() != m || static_cast<Eigen::Index>(old_values.size()) != m) {
    throw std::invalid_argument("valueLoss: values, returns and old values differ in size");
  }
  d_values.resize(1, m);
  const float inv_m = 1.0f / static_cast<float>(m);
  float total = 0;
  for (Eigen::Index j = 0; j < m; ++j) {
    const float pred = values(0, j), ret = returns[j], old = old_values[j];
    float loss = (pred - ret) * (pred - ret);
    float grad = pred - ret;
    if (clip > 0) {
      const float vc = old + std::clamp(pred - old, -clip, clip);
      const float loss_c = (vc - ret) * (vc - ret);
      if (loss_c > loss) {
        loss = loss_c;
        grad = std::abs(pred - old) < clip ? vc - ret : 0.0f;  // clamped: constant in pred
      }
    }
    total += 0.5f * loss * inv_m;
    d_values(0, j) = grad * inv_m;
  }
  return total;
}

}  // namespace cbtrl::rl
