#pragma once
// The two losses of PPO on one minibatch, with their gradients, as free functions
// so that they can be checked against finite differences.

#include <span>

#include "cbtrl/nn/matrix.h"
#include "cbtrl/rl/action_masks.h"
#include "cbtrl/rl/policy_head.h"

namespace cbtrl::rl {

struct PolicyLossTerms {
  float surrogate = 0;      ///< mean of max(-A r, -A clip(r))
  float entropy = 0;        ///< mean entropy over the allowed actions
  float approx_kl = 0;      ///< mean of (r - 1) - log r
  float clip_fraction = 0;  ///< share of |r - 1| > clip
};

/// L = mean_b max(-A_b r_b, -A_b clip(r_b, 1-c, 1+c)) - entropy_coef * mean_b H_b,
/// r_b = exp(log pi(a_b|x_b) - log mu(a_b|x_b)), pi given by the head over the
/// network's outputs (one column a sample). Writes dL/doutputs (0 at masked
/// logits of a flat head, exactly) and returns L.
float policyLoss(const nn::ConstMatrixRef& outputs, PolicyHead& head, const ActionMasks& masks, std::span<const int> actions,
                 std::span<const float> behaviour_log_probs, std::span<const float> advantages, float clip, float entropy_coef,
                 nn::Matrix& d_outputs, PolicyLossTerms* terms = nullptr);

/// L = 0.5 mean_b max((v - R)^2, (v_old + clip(v - v_old, -c, c) - R)^2), or the
/// unclipped 0.5 mean (v - R)^2 when clip <= 0. Writes dL/dv (1 x B), returns L.
float valueLoss(const nn::ConstMatrixRef& values, std::span<const float> returns, std::span<const float> old_values, float clip,
                nn::Matrix& d_values);

}  // namespace cbtrl::rl
