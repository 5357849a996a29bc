#pragma once
// Double DQN (van Hasselt et al. 2016) with a target network, experience replay,
// and invalid-action masking everywhere an action is chosen: epsilon-greedy
// explores only allowed actions, and the bootstrap argmax at x' is taken over the
// actions allowed at x' (forgetting the next-state mask is the classic bug).

#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include "cbtrl/nn/adam.h"
#include "cbtrl/nn/mlp.h"
#include "cbtrl/rl/replay_buffer.h"

namespace cbtrl::rl {

struct DqnConfig {  // defaults of Stable-Baselines3's DQN
  std::vector<int> hidden = {64, 64};
  float learning_rate = 1e-4f;
  float gamma = 0.99f;
  int batch_size = 32;
  int buffer_size = 100'000;
  int learning_starts = 100;
  int train_frequency = 4;            ///< environment steps per gradient step
  int target_update_interval = 1000;  ///< in environment steps; tau-weighted copy
  float tau = 1.0f;
  float exploration_fraction = 0.1f;
  float exploration_initial = 1.0f;
  float exploration_final = 0.05f;
  float max_grad_norm = 10.0f;
  bool double_q = true;
  bool huber_loss = true;  ///< smooth L1 (delta 1), else squared error
};

struct DqnStats {
  float loss = 0;
  float mean_q = 0;
  float grad_norm = 0;
};

class DqnLearner {
 public:
  DqnLearner(int observations, int actions, const DqnConfig& config, std::uint64_t seed);

  int observations() const { return observations_; }
  int actions() const { return actions_; }
  const DqnConfig& config() const { return config_; }
  nn::Mlp& network() { return online_; }
  const nn::Mlp& network() const { return online_; }
  const nn::Mlp& target() const { return target_; }
  ReplayBuffer& replay() { return replay_; }

  /// epsilon-greedy over the allowed actions (mask empty: all).
  int act(std::span<const float> observation, std::span<const std::uint64_t> mask, float epsilon, std::mt19937_64& rng) const;
  /// Exploration rate after `step` of `total` environment steps.
  float epsilon(long step, long total) const;

  /// One gradient step on a replay sample (double-DQN targets with next masks).
  DqnStats train(std::mt19937_64& rng);
  /// target <- tau * online + (1 - tau) * target.
  void updateTarget();

  /// Records one environment step and trains / syncs on the configured cadence.
  /// Returns the gradient step's statistics if one ran.
  std::optional<DqnStats> observe(std::span<const float> observation, int action, float reward,
                                  std::span<const float> next_observation, bool terminated,
                                  std::span<const std::uint64_t> next_mask, std::mt19937_64& rng);
  long steps() const { return steps_; }

 private:
  int observations_, actions_;
  DqnConfig config_;
  nn::Mlp online_, target_;
  nn::Adam adam_;
  ReplayBuffer replay_;
  ReplaySample sample_;
  mutable nn::MlpCache act_cache_;
  nn::MlpCache online_cache_, next_online_cache_, target_cache_;
  long steps_ = 0;
};

}  // namespace cbtrl::rl
