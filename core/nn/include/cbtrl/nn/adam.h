#pragma once
// Adam (Kingma & Ba 2015) on a flat parameter vector, with global gradient-norm
// clipping (as PPO implementations do before every step).

#include <cstdint>
#include <span>
#include <vector>

namespace cbtrl::nn {

struct AdamConfig {
  float learning_rate = 3e-4f;
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float epsilon = 1e-5f;       ///< CleanRL's PPO uses 1e-5 (PyTorch's default is 1e-8)
  float max_grad_norm = 0.0f;  ///< 0: no clipping
};

class Adam {
 public:
  Adam(std::size_t parameters, AdamConfig config);

  /// One update; returns the gradient's global L2 norm before clipping.
  float step(std::span<float> parameters, std::span<const float> gradients);

  void setLearningRate(float lr) { config_.learning_rate = lr; }
  float learningRate() const { return config_.learning_rate; }
  std::uint64_t steps() const { return t_; }
  /// The moment estimates, for a checkpoint that a restart goes on from.
  std::span<const float> firstMoments() const { return m_; }
  std::span<const float> secondMoments() const { return v_; }
  /// Puts back a checkpoint's state; throws std::invalid_argument on a wrong size
  /// or a non-finite or negative second moment, leaving the optimiser unchanged.
  void restore(std::uint64_t steps, std::span<const float> first, std::span<const float> second);
  const AdamConfig& config() const { return config_; }

 private:
  AdamConfig config_;
  std::vector<float> m_, v_;
  std::uint64_t t_ = 0;
};

}  // namespace cbtrl::nn
