#pragma once
// A policy network (logits) and a value network, separate as in CleanRL's PPO.

#include <cstdint>
#include <memory>
#include <random>
#include <span>

#include "cbtrl/nn/mlp.h"
#include "cbtrl/rl/action_masks.h"
#include "cbtrl/rl/policy_head.h"

namespace cbtrl::rl {

struct ActorCriticSpec {
  int observations = 1;
  int actions = 2;
  std::vector<int> hidden = {64, 64};
  nn::Activation activation = nn::Activation::Tanh;
  /// Empty: a flat head (one logit per action). Else a factored head over these
  /// mixed-radix factors, whose product must be `actions` (policy_head.h).
  std::vector<int> action_factors = {};
};

/// What an actor stores with each step, so a learner can train on it later.
struct ActionChoice {
  int action = 0;
  float log_prob = 0;  ///< behaviour log-probability log mu(a|x), over the allowed set
  float value = 0;     ///< V(x) at acting time
};

class ActorCritic {
 public:
  ActorCritic(const ActorCriticSpec& spec, std::uint64_t seed);
  ActorCritic(const ActorCritic& other);
  ActorCritic& operator=(const ActorCritic&) = delete;

  int observations() const { return spec_.observations; }
  int actions() const { return spec_.actions; }
  nn::Mlp& policy() { return policy_; }
  const nn::Mlp& policy() const { return policy_; }
  nn::Mlp& value() { return value_; }
  const nn::Mlp& value() const { return value_; }
  /// How the policy network's outputs become a distribution (flat or factored).
  PolicyHead& head() const { return *head_; }

  /// Acts on one observation under one mask (mask == empty span: all allowed).
  ActionChoice act(std::span<const float> observation, std::span<const std::uint64_t> mask, std::mt19937_64& rng,
                   bool greedy = false) const;
  /// Acts on a batch with one forward pass of each network: observations are
  /// observations() x B, masks[j] the mask of column j (empty: all allowed),
  /// rngs[j] its random stream; writes out[j].
  void actBatch(const nn::ConstMatrixRef& observations, std::span<const std::span<const std::uint64_t>> masks,
                std::span<std::mt19937_64* const> rngs, bool greedy, std::span<ActionChoice> out) const;

  /// Behaviour exploration: a sampled (not greedy) action is, with probability
  /// epsilon, uniform over the allowed actions instead of drawn from pi, and its
  /// log_prob is that of the mixture (1 - epsilon) pi + epsilon uniform, so that
  /// PPO's ratio pi / mu corrects for it. 0 (the default) acts from pi alone.
  void setExploration(float epsilon);
  float exploration() const { return exploration_; }

 private:
  ActorCriticSpec spec_;
  nn::Mlp policy_;
  nn::Mlp value_;
  std::unique_ptr<PolicyHead> head_;  // scratch inside: used by one thread
  float exploration_ = 0;
  mutable nn::MlpCache policy_cache_, value_cache_;  // inference scratch
};

}  // namespace cbtrl::rl
