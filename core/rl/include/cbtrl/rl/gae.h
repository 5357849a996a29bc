#pragma once
// Generalised advantage estimation (Schulman et al. 2016) over one segment of
// consecutive steps of one environment with no episode boundary inside it.

#include <span>

namespace cbtrl::rl {

/// A_t = sum_k (gamma*lambda)^k delta_{t+k}, delta_t = r_t + gamma V(x_{t+1}) - V(x_t),
/// with V(x_T) = bootstrap_value after the last step (0 if it terminated; the value
/// of the next state if it was truncated or the segment was cut). returns = A + V.
void computeGae(std::span<const float> rewards, std::span<const float> values, float bootstrap_value, bool terminated,
                float gamma, float lambda, std::span<float> advantages, std::span<float> returns);

}  // namespace cbtrl::rl
