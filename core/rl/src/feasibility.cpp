#include "cbtrl/rl/feasibility.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "cbtrl/rl/schedule.h"

namespace cbtrl::rl {

void FeasibilityDataset::add(std::span<const float> x, int action, std::span<const float> next_x, int label,
                             int next_label, bool terminal) {
  const auto fail = [](const std::string& what) { throw std::invalid_argument("FeasibilityDataset::add: " + what); };
  if (static_cast<int>(x.size()) != observations_ || static_cast<int>(next_x.size()) != observations_) {
    fail("observation sizes " + std::to_string(x.size()) + "/" + std::to_string(next_x.size()) + ", expected " +
         std::to_string(observations_));
  }
  if ((label != 1 && label != -1) || (next_label != 1 && next_label != -1)) fail("labels must be +1 or -1");
  if (action < 0) fail("negative action");
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(next_x[i])) fail("observation value " + std::to_string(i) + " is not finite");
  }
  x_.insert(x_.end(), x.begin(), x.end());
  next_x_.insert(next_x_.end(), next_x.begin(), next_x.end());
  actions_.push_back(action);
  labels_.push_back(static_cast<std::int8_t>(label));
  next_labels_.push_back(static_cast<std::int8_t>(next_label));
  terminal_.push_back(terminal ? 1 : 0);
  if (label != next_label) boundary_.push_back(static_cast<int>(actions_.size()) - 1);
}

std::span<const float> FeasibilityDataset::observation(int i) const {
  return {x_.data() + static_cast<std::size_t>(i) * observations_, static_cast<std::size_t>(observations_)};
}
std::span<const float> FeasibilityDataset::nextObservation(int i) const {
  return {next_x_.data() + static_cast<std::size_t>(i) * observations_, static_cast<std::size_t>(observations_)};
}

FeasibilityEstimator::FeasibilityEstimator(int observations, int actions, const FeasibilityConfig& config,
                                           std::uint64_t seed)
    : config_(config),
      network_(nn::mlpSpec(observations, config.hidden, actions, config.activation, 1.0f), seed),
      target_(network_),
      adam_(network_.parameters().size(),
            nn::AdamConfig{config.learning_rate, 0.9f, 0.999f, 1e-8f, config.max_grad_norm}) {}

float FeasibilityEstimator::gamma() const {
  const float progress =
      config_.anneal_updates > 0 ? static_cast<float>(updates_) / static_cast<float>(config_.anneal_updates) : 1.0f;
  return discountAnnealing(config_.gamma_start, config_.gamma_end, progress);
}

FeasibilityStats FeasibilityEstimator::train(const FeasibilityDataset& data, int updates, std::mt19937_64& rng) {
  if (data.observations() != observations()) {
    throw std::invalid_argument("FeasibilityEstimator::train: dataset observations have " +
                                std::to_string(data.observations()) + " values, the estimator takes " +
                                std::to_string(observations()));
  }
  FeasibilityStats stats;
  if (data.size() == 0 || updates <= 0) return stats;
  const int b = std::min(config_.batch_size, data.size());
  const int obs = observations();
  std::uniform_int_distribution<int> pick(0, data.size() - 1);
  const auto& boundary = data.boundaryRows();
  const int from_boundary = boundary.empty() ? 0 : static_cast<int>(config_.boundary_fraction * static_cast<float>(b));
  std::uniform_int_distribution<std::size_t> pick_boundary(0, boundary.empty() ? 0 : boundary.size() - 1);
  std::vector<int> idx(b);
  for (int u = 0; u < updates; ++u) {
    x_.resize(obs, b);
    next_x_.resize(obs, b);
    for (int j = 0; j < b; ++j) {
      idx[j] = j < from_boundary ? boundary[pick_boundary(rng)] : pick(rng);
      if (data.action(idx[j]) >= actions()) throw std::invalid_argument("FeasibilityEstimator::train: action out of range");
      x_.col(j) = Eigen::Map<const Eigen::VectorXf>(data.observation(idx[j]).data(), obs);
      next_x_.col(j) = Eigen::Map<const Eigen::VectorXf>(data.nextObservation(idx[j]).data(), obs);
    }
    const float g = gamma();
    const nn::Matrix& q = network_.forward(x_, cache_);
    const nn::Matrix& q_next = target_.forward(next_x_, target_cache_);
    const nn::Matrix* q_next_online = config_.double_q ? &network_.forward(next_x_, online_next_cache_) : nullptr;
    d_q_.setZero(actions(), b);
    float loss = 0;
    for (int j = 0; j < b; ++j) {
      const int i = idx[j];
      const float l = static_cast<float>(data.label(i));
      // A terminal x' is absorbing: its value is the fixed point of the target, its label.
      // Otherwise the bootstrap is capped by x''s own label: the exact V satisfies
      // V(x') <= l(x'), so a step out of C gets its target -1 + 2(1 - gamma) at once
      // instead of the network's (smooth, too high) guess just past the boundary.
      const float next_label = static_cast<float>(data.nextLabel(i));
      float v_bootstrap = 0;
      if (q_next_online) {
        Eigen::Index best = 0;
        q_next_online->col(j).maxCoeff(&best);
        v_bootstrap = q_next(best, j);
      } else {
        v_bootstrap = q_next.col(j).maxCoeff();
      }
      const float v_next = data.terminal(i) ? next_label : std::min(next_label, v_bootstrap);
      const float y = (1 - g) * l + g * std::min(l, v_next);
      const float diff = q(data.action(i), j) - y;
      loss += diff * diff;
      d_q_(data.action(i), j) = 2 * diff / static_cast<float>(b);
    }
    network_.zeroGradients();
    network_.backward(cache_, d_q_);
    adam_.step(network_.parameters(), network_.gradients());
    ++updates_;
    if (updates_ % config_.target_update_interval == 0) {
      std::copy(network_.parameters().begin(), network_.parameters().end(), target_.parameters().begin());
    }
    stats.loss += loss / static_cast<float>(b);
  }
  stats.loss /= static_cast<float>(updates);
  stats.gamma = gamma();
  stats.updates = updates;
  return stats;
}

void FeasibilityEstimator::qValues(const nn::ConstMatrixRef& x, nn::Matrix& out) const {
  out = network_.forward(x, query_cache_);
}

void FeasibilityEstimator::qValues(std::span<const float> x, std::span<float> out) const {
  if (static_cast<int>(x.size()) != observations() || static_cast<int>(out.size()) != actions()) {
    throw std::invalid_argument("FeasibilityEstimator::qValues: wrong observation or output size");
  }
  const Eigen::Map<const nn::Matrix> in(x.data(), observations(), 1);
  const nn::Matrix& q = network_.forward(in, query_cache_);
  std::copy(q.data(), q.data() + actions(), out.begin());
}

}  // namespace cbtrl::rl
