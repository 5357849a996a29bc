#include "cbtrl/rl/actor_critic.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cbtrl::rl {

// Output gains as CleanRL: 0.01 for the policy head (near-uniform start), 1 for the value.
ActorCritic::ActorCritic(const ActorCriticSpec& spec, std::uint64_t seed)
    : spec_(spec),
      policy_(nn::mlpSpec(spec.observations, spec.hidden, makePolicyHead(spec.actions, spec.action_factors)->outputs(),
                          spec.activation, 0.01f),
              seed),
      value_(nn::mlpSpec(spec.observations, spec.hidden, 1, spec.activation, 1.0f), seed + 1),
      head_(makePolicyHead(spec.actions, spec.action_factors)) {}

ActorCritic::ActorCritic(const ActorCritic& other)
    : spec_(other.spec_),
      policy_(other.policy_),
      value_(other.value_),
      head_(other.head_->clone()),
      exploration_(other.exploration_) {}

void ActorCritic::setExploration(float epsilon) {
  if (!(epsilon >= 0 && epsilon <= 1)) {
    throw std::invalid_argument("ActorCritic::setExploration: epsilon " + std::to_string(epsilon) + " is not in [0, 1]");
  }
  exploration_ = epsilon;
}

ActionChoice ActorCritic::act(std::span<const float> observation, std::span<const std::uint64_t> mask, std::mt19937_64& rng,
                              bool greedy) const {
  if (static_cast<int>(observation.size()) != spec_.observations) {
    throw std::invalid_argument("ActorCritic::act: observation has " + std::to_string(observation.size()) + " values, expected " +
                                std::to_string(spec_.observations));
  }
  const Eigen::Map<const nn::Matrix> x(observation.data(), spec_.observations, 1);
  std::mt19937_64* rngs[] = {&rng};
  ActionChoice c;
  actBatch(x, std::span(&mask, 1), rngs, greedy, std::span(&c, 1));
  return c;
}

void ActorCritic::actBatch(const nn::ConstMatrixRef& observations, std::span<const std::span<const std::uint64_t>> masks,
                           std::span<std::mt19937_64* const> rngs, bool greedy, std::span<ActionChoice> out) const {
  const auto n = static_cast<std::size_t>(observations.cols());
  if (observations.rows() != spec_.observations || masks.size() != n || rngs.size() != n || out.size() != n) {
    throw std::invalid_argument("ActorCritic::actBatch: " + std::to_string(observations.rows()) + " x " + std::to_string(n) +
                                " observations (the policy takes " + std::to_string(spec_.observations) + ") with " +
                                std::to_string(masks.size()) + " masks, " + std::to_string(rngs.size()) + " streams and " +
                                std::to_string(out.size()) + " outputs");
  }
  const nn::Matrix& outputs = policy_.forward(observations, policy_cache_);
  const nn::Matrix& values = value_.forward(observations, value_cache_);
  const auto rows = static_cast<std::size_t>(outputs.rows());
  const bool explore = !greedy && exploration_ > 0;
  for (std::size_t j = 0; j < n; ++j) {
    const std::span<const float> logits(outputs.col(static_cast<Eigen::Index>(j)).data(), rows);
    HeadChoice c;
    if (explore && std::uniform_real_distribution<float>(0.0f, 1.0f)(*rngs[j]) < exploration_) {
      c.action = uniformAllowedAction(masks[j], spec_.actions, *rngs[j]);
      c.log_prob = head_->evaluate(logits, masks[j], c.action).log_prob;
    } else {
      c = head_->choose(logits, masks[j], *rngs[j], greedy);
    }
    if (explore) {
      const double uniform = 1.0 / allowedCount(masks[j], spec_.actions);
      c.log_prob = static_cast<float>(std::log((1.0 - exploration_) * std::exp(double{c.log_prob}) + exploration_ * uniform));
    }
    out[j] = {c.action, c.log_prob, values(0, static_cast<Eigen::Index>(j))};
  }
}

}  // namespace cbtrl::rl
