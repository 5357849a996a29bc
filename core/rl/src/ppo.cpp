#include "cbtrl/rl/ppo.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "cbtrl/rl/ppo_losses.h"

namespace cbtrl::rl {

namespace {

nn::AdamConfig adamConfig(const PpoConfig& c) {
  nn::AdamConfig a;
  a.learning_rate = c.learning_rate;
  a.max_grad_norm = 0;  // clipped jointly over both networks in update()
  return a;
}

float squaredNorm(std::span<const float> v) {
  double s = 0;
  for (const float x : v) s += static_cast<double>(x) * x;
  return static_cast<float>(s);
}

void scale(std::span<float> v, float c) {
  for (float& x : v) x *= c;
}

float variance(const std::vector<float>& v) {
  if (v.size() < 2) return 0;
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  double s = 0;
  for (const float x : v) s += (x - mean) * (x - mean);
  return static_cast<float>(s / static_cast<double>(v.size()));
}

}  // namespace

PpoLearner::PpoLearner(const ActorCriticSpec& spec, const PpoConfig& config, std::uint64_t seed)
    : config_(config),
      model_(spec, seed),
      policy_adam_(model_.policy().parameters().size(), adamConfig(config)),
      value_adam_(model_.value().parameters().size(), adamConfig(config)),
      rng_(seed ^ 0x9E3779B97F4A7C15ULL) {}

void PpoLearner::setLearningRate(float lr) {
  policy_adam_.setLearningRate(lr);
  value_adam_.setLearningRate(lr);
}

void PpoLearner::checkBatch(const PpoBatch& b) const {
  const auto n = static_cast<std::size_t>(b.size());
  const auto bad = [](const std::string& what) { throw std::invalid_argument("PpoLearner::update: " + what); };
  if (n == 0) bad("empty batch");
  if (b.observations.rows() != model_.observations()) {
    bad("observations have " + std::to_string(b.observations.rows()) + " rows, the policy takes " +
        std::to_string(model_.observations()));
  }
  if (static_cast<std::size_t>(b.observations.cols()) != n || b.behaviour_log_probs.size() != n || b.advantages.size() != n ||
      b.returns.size() != n || b.values.size() != n || static_cast<std::size_t>(b.masks.size()) != n) {
    bad("observations, masks, log-probabilities, advantages, returns and values must all have " + std::to_string(n) + " entries");
  }
  if (b.masks.actions() != model_.actions()) bad("masks are over " + std::to_string(b.masks.actions()) + " actions");
  for (std::size_t i = 0; i < n; ++i) {
    if (b.actions[i] < 0 || b.actions[i] >= model_.actions()) bad("action of sample " + std::to_string(i) + " out of range");
    if (!b.masks.allowed(static_cast<int>(i), b.actions[i])) {
      bad("sample " + std::to_string(i) + " took action " + std::to_string(b.actions[i]) + ", which its mask forbids");
    }
    if (!std::isfinite(b.advantages[i]) || !std::isfinite(b.returns[i]) || !std::isfinite(b.behaviour_log_probs[i])) {
      bad("sample " + std::to_string(i) + " has a non-finite advantage, return or log-probability");
    }
  }
  if (!b.observations.allFinite()) bad("observations are not all finite");
}

PpoStats PpoLearner::update(const PpoBatch& batch) {
  checkBatch(batch);
  const int n = batch.size();
  const int mb = std::max(1, std::min(config_.minibatch_size, n));
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);

  PpoStats stats;
  nn::Mlp& policy = model_.policy();
  nn::Mlp& value = model_.value();
  nn::Matrix x;
  for (int epoch = 0; epoch < config_.epochs && !stats.stopped_early; ++epoch) {
    std::shuffle(order.begin(), order.end(), rng_);
    float epoch_kl = 0;
    int epoch_minibatches = 0;
    for (int start = 0; start < n; start += mb) {
      const int m = std::min(mb, n - start);
      const std::span<const int> idx(order.data() + start, static_cast<std::size_t>(m));
      x.resize(batch.observations.rows(), m);
      std::vector<float> adv(m);
      for (int j = 0; j < m; ++j) {
        x.col(j) = batch.observations.col(idx[j]);
        adv[j] = batch.advantages[idx[j]];
      }
      if (config_.normalise_advantages && m > 1) {
        const float mean = std::accumulate(adv.begin(), adv.end(), 0.0f) / static_cast<float>(m);
        float var = 0;
        for (const float a : adv) var += (a - mean) * (a - mean);
        const float sd = std::sqrt(var / static_cast<float>(m - 1));  // unbiased, as torch.std
        for (float& a : adv) a = (a - mean) / (sd + 1e-8f);
      }
      const ActionMasks masks = batch.masks.gather(idx);

      std::vector<int> actions(m);
      std::vector<float> behaviour(m), returns(m), old_values(m);
      for (int j = 0; j < m; ++j) {
        actions[j] = batch.actions[idx[j]];
        behaviour[j] = batch.behaviour_log_probs[idx[j]];
        returns[j] = batch.returns[idx[j]];
        old_values[j] = batch.values[idx[j]];
      }
      PolicyLossTerms terms;
      policyLoss(policy.forward(x, policy_cache_), model_.head(), masks, actions, behaviour, adv, config_.clip_coef,
                 config_.entropy_coef, d_logits_, &terms);
      policy.zeroGradients();
      policy.backward(policy_cache_, d_logits_);

      const float v_loss = valueLoss(value.forward(x, value_cache_), returns, old_values,
                                     config_.clip_value_loss ? config_.clip_coef : 0.0f, d_values_);
      d_values_ *= config_.value_coef;
      value.zeroGradients();
      value.backward(value_cache_, d_values_);

      const float norm = std::sqrt(squaredNorm(policy.gradients()) + squaredNorm(value.gradients()));
      if (!std::isfinite(norm)) throw std::runtime_error("PpoLearner::update: gradient is not finite");
      if (config_.max_grad_norm > 0 && norm > config_.max_grad_norm) {
        const float c = config_.max_grad_norm / (norm + 1e-6f);
        scale(policy.gradients(), c);
        scale(value.gradients(), c);
      }
      policy_adam_.step(policy.parameters(), policy.gradients());
      value_adam_.step(value.parameters(), value.gradients());

      stats.policy_loss += terms.surrogate;
      stats.value_loss += v_loss;
      stats.entropy += terms.entropy;
      stats.approx_kl += terms.approx_kl;
      stats.clip_fraction += terms.clip_fraction;
      stats.grad_norm += norm;
      ++stats.minibatches;
      epoch_kl += terms.approx_kl;
      ++epoch_minibatches;
    }
    if (config_.target_kl > 0 && epoch_kl / static_cast<float>(epoch_minibatches) > config_.target_kl) {
      stats.stopped_early = true;
    }
  }
  const float k = 1.0f / static_cast<float>(stats.minibatches);
  stats.policy_loss *= k;
  stats.value_loss *= k;
  stats.entropy *= k;
  stats.approx_kl *= k;
  stats.clip_fraction *= k;
  stats.grad_norm *= k;
  std::vector<float> residual(n);
  for (int i = 0; i < n; ++i) residual[i] = batch.returns[i] - batch.values[i];
  const float var_returns = variance(batch.returns);
  stats.explained_variance = var_returns == 0 ? 0.0f : 1.0f - variance(residual) / var_returns;
  return stats;
}

}  // namespace cbtrl::rl
