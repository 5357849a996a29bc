#pragma once
// A ring buffer of transitions for DQN, with the mask of the *next* state, so the
// bootstrap max is taken over the actions allowed there.

#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "cbtrl/nn/matrix.h"
#include "cbtrl/rl/action_masks.h"

namespace cbtrl::rl {

struct ReplaySample {
  nn::Matrix observations;       ///< obs_dim x B
  nn::Matrix next_observations;  ///< obs_dim x B
  std::vector<int> actions;
  std::vector<float> rewards;
  std::vector<std::uint8_t> terminated;  ///< 1: no bootstrap (truncation is not termination)
  ActionMasks next_masks;
};

class ReplayBuffer {
 public:
  ReplayBuffer(int observations, int actions, int capacity);

  /// next_mask empty: all actions allowed at x'.
  void add(std::span<const float> observation, int action, float reward, std::span<const float> next_observation, bool terminated,
           std::span<const std::uint64_t> next_mask = {});
  int size() const { return size_; }
  int capacity() const { return capacity_; }
  /// Uniform sample with replacement.
  void sample(int batch, std::mt19937_64& rng, ReplaySample& out) const;

 private:
  int observations_, actions_, capacity_;
  int size_ = 0, next_ = 0;
  std::vector<float> obs_, next_obs_, rewards_;
  std::vector<int> actions_taken_;
  std::vector<std::uint8_t> terminated_;
  ActionMasks next_masks_;
};

}  // namespace cbtrl::rl
