#include "cbtrl/rl/dqn.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "cbtrl/rl/schedule.h"

namespace cbtrl::rl {

namespace {

bool allowedIn(std::span<const std::uint64_t> mask, int a) {
  return mask.empty() || ((mask[static_cast<std::size_t>(a) >> 6] >> (a & 63)) & 1U);
}

// argmax over the allowed actions of one column of Q-values; -1 if none allowed.
int argmaxAllowed(const Eigen::Ref<const Eigen::VectorXf>& q, std::span<const std::uint64_t> mask) {
  int best = -1;
  float best_q = -std::numeric_limits<float>::infinity();
  for (Eigen::Index a = 0; a < q.size(); ++a) {
    if (allowedIn(mask, static_cast<int>(a)) && (best < 0 || q[a] > best_q)) {
      best = static_cast<int>(a);
      best_q = q[a];
    }
  }
  return best;
}

}  // namespace

DqnLearner::DqnLearner(int observations, int actions, const DqnConfig& config, std::uint64_t seed)
    : observations_(observations),
      actions_(actions),
      config_(config),
      online_(nn::mlpSpec(observations, config.hidden, actions, nn::Activation::ReLU, 1.0f), seed),
      target_(online_),
      adam_(online_.parameters().size(), nn::AdamConfig{config.learning_rate, 0.9f, 0.999f, 1e-8f, config.max_grad_norm}),
      replay_(observations, actions, config.buffer_size) {}

int DqnLearner::act(std::span<const float> observation, std::span<const std::uint64_t> mask, float epsilon,
                    std::mt19937_64& rng) const {
  if (static_cast<int>(observation.size()) != observations_) {
    throw std::invalid_argument("DqnLearner::act: observation has " + std::to_string(observation.size()) + " values, expected " +
                                std::to_string(observations_));
  }
  if (std::uniform_real_distribution<float>(0.0f, 1.0f)(rng) < epsilon) {
    return uniformAllowedAction(mask, actions_, rng);  // throws on a mask that allows nothing
  }
  const Eigen::Map<const nn::Matrix> x(observation.data(), observations_, 1);
  const int a = argmaxAllowed(online_.forward(x, act_cache_).col(0), mask);
  if (a < 0) throw std::invalid_argument("DqnLearner::act: the mask allows no action");
  return a;
}

float DqnLearner::epsilon(long step, long total) const {
  const float progress = total > 0 ? static_cast<float>(step) / static_cast<float>(total) : 1.0f;
  return linearSchedule(config_.exploration_initial, config_.exploration_final, progress, config_.exploration_fraction);
}

DqnStats DqnLearner::train(std::mt19937_64& rng) {
  replay_.sample(config_.batch_size, rng, sample_);
  const int b = config_.batch_size;
  const nn::Matrix& q = online_.forward(sample_.observations, online_cache_);
  const nn::Matrix& q_target_next = target_.forward(sample_.next_observations, target_cache_);
  const nn::Matrix* q_online_next = config_.double_q ? &online_.forward(sample_.next_observations, next_online_cache_) : nullptr;

  nn::Matrix d_q = nn::Matrix::Zero(actions_, b);
  DqnStats stats;
  for (int j = 0; j < b; ++j) {
    float bootstrap = 0;
    if (!sample_.terminated[j]) {
      const auto mask = sample_.next_masks.row(j);
      // Double DQN: the online network picks a* among the allowed actions at x',
      // the target network values it.
      const int a_star = argmaxAllowed(q_online_next ? q_online_next->col(j) : q_target_next.col(j), mask);
      if (a_star < 0) throw std::runtime_error("DqnLearner::train: a stored next-state mask allows no action");
      bootstrap = q_target_next(a_star, j);
    }
    const float y = sample_.rewards[j] + config_.gamma * bootstrap;
    const float diff = q(sample_.actions[j], j) - y;
    if (config_.huber_loss) {
      stats.loss += std::abs(diff) < 1 ? 0.5f * diff * diff : std::abs(diff) - 0.5f;
      d_q(sample_.actions[j], j) = std::clamp(diff, -1.0f, 1.0f) / static_cast<float>(b);
    } else {
      stats.loss += diff * diff;
      d_q(sample_.actions[j], j) = 2 * diff / static_cast<float>(b);
    }
    stats.mean_q += q(sample_.actions[j], j);
  }
  online_.zeroGradients();
  online_.backward(online_cache_, d_q);
  stats.grad_norm = adam_.step(online_.parameters(), online_.gradients());
  stats.loss /= static_cast<float>(b);
  stats.mean_q /= static_cast<float>(b);
  return stats;
}

void DqnLearner::updateTarget() {
  auto dst = target_.parameters();
  const auto src = online_.parameters();
  const float tau = config_.tau;
  for (std::size_t i = 0; i < dst.size(); ++i) dst[i] = tau * src[i] + (1 - tau) * dst[i];
}

std::optional<DqnStats> DqnLearner::observe(std::span<const float> observation, int action, float reward,
                                            std::span<const float> next_observation, bool terminated,
                                            std::span<const std::uint64_t> next_mask, std::mt19937_64& rng) {
  replay_.add(observation, action, reward, next_observation, terminated, next_mask);
  ++steps_;
  std::optional<DqnStats> trained;
  if (steps_ > config_.learning_starts && steps_ % config_.train_frequency == 0) trained = train(rng);
  if (steps_ % config_.target_update_interval == 0) updateTarget();
  return trained;
}

}  // namespace cbtrl::rl
