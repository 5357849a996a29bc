#pragma once
// What acts for a controller: a policy network (PPO) or Q-network (DQN), behind
// one call. Observations are already normalised.

#include <cstdint>
#include <random>
#include <span>

#include "cbtrl/nn/mlp.h"
#include "cbtrl/rl/actor_critic.h"

namespace cbtrl::rl {

class Policy {
 public:
  virtual ~Policy() = default;
  /// `mask` empty: every action allowed. `greedy`: the most likely / best action.
  virtual ActionChoice act(std::span<const float> observation, std::span<const std::uint64_t> mask, std::mt19937_64& rng,
                           bool greedy) const = 0;
  /// A batch: observations are inputs x B (one column a sample), masks[j] the
  /// mask of column j, rngs[j] its random stream. The default acts column by column;
  /// network policies override it with one forward pass for the batch.
  virtual void actBatch(const nn::ConstMatrixRef& observations, std::span<const std::span<const std::uint64_t>> masks,
                        std::span<std::mt19937_64* const> rngs, bool greedy, std::span<ActionChoice> out) const;
};

/// Samples from a masked categorical policy.
class ActorCriticPolicy final : public Policy {
 public:
  explicit ActorCriticPolicy(const ActorCritic& model) : model_(model) {}
  ActionChoice act(std::span<const float> observation, std::span<const std::uint64_t> mask, std::mt19937_64& rng,
                   bool greedy) const override {
    return model_.act(observation, mask, rng, greedy);
  }
  void actBatch(const nn::ConstMatrixRef& observations, std::span<const std::span<const std::uint64_t>> masks,
                std::span<std::mt19937_64* const> rngs, bool greedy, std::span<ActionChoice> out) const override {
    model_.actBatch(observations, masks, rngs, greedy, out);
  }

 private:
  const ActorCritic& model_;
};

/// A hand-written controller: always the same action (the first allowed one if a
/// mask forbids it); log-probability 0.
class FixedActionPolicy final : public Policy {
 public:
  explicit FixedActionPolicy(int action) : action_(action) {}
  ActionChoice act(std::span<const float> observation, std::span<const std::uint64_t> mask, std::mt19937_64& rng,
                   bool greedy) const override;

 private:
  int action_;
};

/// Epsilon-greedy over the allowed actions of a Q-network (greedy: epsilon 0).
class QPolicy final : public Policy {
 public:
  QPolicy(const nn::Mlp& q, const float& epsilon) : q_(q), epsilon_(epsilon) {}
  ActionChoice act(std::span<const float> observation, std::span<const std::uint64_t> mask, std::mt19937_64& rng,
                   bool greedy) const override;

 private:
  const nn::Mlp& q_;
  const float& epsilon_;
  mutable nn::MlpCache cache_;
};

}  // namespace cbtrl::rl
