#include "cbtrl/nn/adam.h"

#include <Eigen/Core>

#include <cmath>
#include <stdexcept>

namespace cbtrl::nn {

Adam::Adam(std::size_t parameters, AdamConfig config) : config_(config), m_(parameters, 0.0f), v_(parameters, 0.0f) {}

void Adam::restore(std::uint64_t steps, std::span<const float> first, std::span<const float> second) {
  if (first.size() != m_.size() || second.size() != v_.size()) {
    throw std::invalid_argument("Adam::restore: expected " + std::to_string(m_.size()) + " moments of each kind, got " +
                                std::to_string(first.size()) + " and " + std::to_string(second.size()));
  }
  for (std::size_t i = 0; i < first.size(); ++i) {
    if (!std::isfinite(first[i]) || !std::isfinite(second[i]) || second[i] < 0) {
      throw std::invalid_argument("Adam::restore: moment " + std::to_string(i) + " is not finite or is negative");
    }
  }
  m_.assign(first.begin(), first.end());
  v_.assign(second.begin(), second.end());
  t_ = steps;
}

float Adam::step(std::span<float> parameters, std::span<const float> gradients) {
  if (parameters.size() != m_.size() || gradients.size() != m_.size()) {
    throw std::invalid_argument("Adam::step: expected " + std::to_string(m_.size()) + " parameters and gradients");
  }
  // Eigen's vectorised reductions and element-wise expressions: the element-wise
  // update is exactly the scalar one; the norm sums in Eigen's (fixed) order.
  const Eigen::Map<const Eigen::ArrayXf> g(gradients.data(), static_cast<Eigen::Index>(gradients.size()));
  const float norm = std::sqrt(static_cast<float>(g.cast<double>().square().sum()));
  if (!std::isfinite(norm)) throw std::runtime_error("Adam::step: gradient is not finite");
  const float scale = (config_.max_grad_norm > 0 && norm > config_.max_grad_norm) ? config_.max_grad_norm / (norm + 1e-6f) : 1.0f;

  ++t_;
  const float b1 = config_.beta1, b2 = config_.beta2;
  const float correction1 = 1.0f - static_cast<float>(std::pow(b1, static_cast<double>(t_)));
  const float correction2 = 1.0f - static_cast<float>(std::pow(b2, static_cast<double>(t_)));
  const float step = config_.learning_rate / correction1;
  const float root2 = std::sqrt(correction2);
  Eigen::Map<Eigen::ArrayXf> m(m_.data(), static_cast<Eigen::Index>(m_.size()));
  Eigen::Map<Eigen::ArrayXf> v(v_.data(), static_cast<Eigen::Index>(v_.size()));
  Eigen::Map<Eigen::ArrayXf> p(parameters.data(), static_cast<Eigen::Index>(parameters.size()));
  const auto scaled = g * scale;
  m = b1 * m + (1 - b1) * scaled;
  v = b2 * v + (1 - b2) * scaled * scaled;
  p -= step * m / (v.sqrt() / root2 + config_.epsilon);
  return norm;
}

}  // namespace cbtrl::nn
