#include "cbtrl/rl/gae.h"

#include <stdexcept>

namespace cbtrl::rl {

void computeGae(std::span<const float> rewards, std::span<const float> values, float bootstrap_value, bool terminated,
                float gamma, float lambda, std::span<float> advantages, std::span<float> returns) {
  const std::size_t n = rewards.size();
  if (values.size() != n || advantages.size() != n || returns.size() != n) {
    throw std::invalid_argument("computeGae: rewards, values, advantages and returns differ in length");
  }
  float next_value = terminated ? 0.0f : bootstrap_value;
  float running = 0;
  for (std::size_t i = n; i-- > 0;) {
    const float delta = rewards[i] + gamma * next_value - values[i];
    running = delta + gamma * lambda * running;
    advantages[i] = running;
    returns[i] = running + values[i];
    next_value = values[i];
  }
}

}  // namespace cbtrl::rl
