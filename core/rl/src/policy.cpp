#include "cbtrl/rl/policy.h"

#include <bit>
#include <limits>
#include <stdexcept>
#include <string>

namespace cbtrl::rl {

void Policy::actBatch(const nn::ConstMatrixRef& observations, std::span<const std::span<const std::uint64_t>> masks,
                      std::span<std::mt19937_64* const> rngs, bool greedy, std::span<ActionChoice> out) const {
  const auto n = static_cast<std::size_t>(observations.cols());
  if (masks.size() != n || rngs.size() != n || out.size() != n) {
    throw std::invalid_argument("Policy::actBatch: " + std::to_string(n) + " observations with " + std::to_string(masks.size()) +
                                " masks, " + std::to_string(rngs.size()) + " streams and " + std::to_string(out.size()) +
                                " outputs");
  }
  for (std::size_t j = 0; j < n; ++j) {
    const auto col = observations.col(static_cast<Eigen::Index>(j));
    out[j] = act(std::span<const float>(col.data(), static_cast<std::size_t>(col.size())), masks[j], *rngs[j], greedy);
  }
}

ActionChoice FixedActionPolicy::act(std::span<const float>, std::span<const std::uint64_t> mask, std::mt19937_64&, bool) const {
  ActionChoice c;
  c.action = action_;
  const auto allowed = [&](int a) { return mask.empty() || ((mask[static_cast<std::size_t>(a) >> 6] >> (a & 63)) & 1U); };
  if (allowed(action_)) return c;
  for (std::size_t w = 0; w < mask.size(); ++w) {
    if (mask[w]) {
      c.action = static_cast<int>(w * 64) + std::countr_zero(mask[w]);
      return c;
    }
  }
  throw std::invalid_argument("FixedActionPolicy: the mask allows no action");
}

ActionChoice QPolicy::act(std::span<const float> observation, std::span<const std::uint64_t> mask, std::mt19937_64& rng,
                          bool greedy) const {
  const int actions = q_.outputs();
  const auto allowed = [&](int a) { return mask.empty() || ((mask[a >> 6] >> (a & 63)) & 1U); };
  ActionChoice c;
  if (!greedy && std::uniform_real_distribution<float>(0.0f, 1.0f)(rng) < epsilon_) {
    c.action = uniformAllowedAction(mask, actions, rng);
    return c;
  }
  const Eigen::Map<const nn::Matrix> x(observation.data(), static_cast<Eigen::Index>(observation.size()), 1);
  const nn::Matrix& q = q_.forward(x, cache_);
  float best = -std::numeric_limits<float>::infinity();
  c.action = -1;
  for (int a = 0; a < actions; ++a) {
    if (allowed(a) && (c.action < 0 || q(a, 0) > best)) c.action = a, best = q(a, 0);
  }
  if (c.action < 0) throw std::invalid_argument("QPolicy: the mask allows no action");
  c.value = best;
  return c;
}

}  // namespace cbtrl::rl
