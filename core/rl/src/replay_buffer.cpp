#include "cbtrl/rl/replay_buffer.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace cbtrl::rl {

ReplayBuffer::ReplayBuffer(int observations, int actions, int capacity)
    : observations_(observations),
      actions_(actions),
      capacity_(capacity),
      obs_(static_cast<std::size_t>(observations) * capacity),
      next_obs_(static_cast<std::size_t>(observations) * capacity),
      rewards_(capacity),
      actions_taken_(capacity),
      terminated_(capacity),
      next_masks_(actions, capacity) {
  if (capacity <= 0) throw std::invalid_argument("ReplayBuffer: capacity must be positive");
}

void ReplayBuffer::add(std::span<const float> observation, int action, float reward, std::span<const float> next_observation,
                       bool terminated, std::span<const std::uint64_t> next_mask) {
  if (static_cast<int>(observation.size()) != observations_ || next_observation.size() != observation.size()) {
    throw std::invalid_argument("ReplayBuffer::add: observation size " + std::to_string(observation.size()) + ", expected " +
                                std::to_string(observations_));
  }
  if (action < 0 || action >= actions_) throw std::invalid_argument("ReplayBuffer::add: action out of range");
  const std::size_t at = static_cast<std::size_t>(next_) * observations_;
  std::copy(observation.begin(), observation.end(), obs_.begin() + static_cast<std::ptrdiff_t>(at));
  std::copy(next_observation.begin(), next_observation.end(), next_obs_.begin() + static_cast<std::ptrdiff_t>(at));
  actions_taken_[next_] = action;
  rewards_[next_] = reward;
  terminated_[next_] = terminated ? 1 : 0;
  auto row = next_masks_.row(next_);
  if (next_mask.empty()) {
    next_masks_.setAll(next_, true);
  } else {
    if (next_mask.size() != row.size()) throw std::invalid_argument("ReplayBuffer::add: mask has the wrong size");
    std::copy(next_mask.begin(), next_mask.end(), row.begin());
  }
  next_ = (next_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
}

void ReplayBuffer::sample(int batch, std::mt19937_64& rng, ReplaySample& out) const {
  if (size_ == 0) throw std::logic_error("ReplayBuffer::sample: buffer is empty");
  out.observations.resize(observations_, batch);
  out.next_observations.resize(observations_, batch);
  out.actions.resize(batch);
  out.rewards.resize(batch);
  out.terminated.resize(batch);
  out.next_masks = ActionMasks(actions_, 0);
  out.next_masks.reserve(batch);
  std::uniform_int_distribution<int> pick(0, size_ - 1);
  for (int b = 0; b < batch; ++b) {
    const int i = pick(rng);
    out.observations.col(b) =
        Eigen::Map<const Eigen::VectorXf>(obs_.data() + static_cast<std::size_t>(i) * observations_, observations_);
    out.next_observations.col(b) =
        Eigen::Map<const Eigen::VectorXf>(next_obs_.data() + static_cast<std::size_t>(i) * observations_, observations_);
    out.actions[b] = actions_taken_[i];
    out.rewards[b] = rewards_[i];
    out.terminated[b] = terminated_[i];
    out.next_masks.append(next_masks_.row(i));
  }
}

}  // namespace cbtrl::rl
