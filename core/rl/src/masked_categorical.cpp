#include "cbtrl/rl/masked_categorical.h"

#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace cbtrl::rl {

namespace {
constexpr float kMinusInf = -std::numeric_limits<float>::infinity();
constexpr float kExpFloor = -80.0f;  // exp(-80) = 1.8e-35, above the smallest normal float
}  // namespace

namespace {
enum class SoftmaxOutcome { Ok, NothingAllowed, NotFinite };

SoftmaxOutcome logSoftmaxInto(std::span<const float> logits, std::span<const std::uint64_t> mask,
                              Eigen::Ref<Eigen::VectorXf> log_probs) {
  const auto actions = static_cast<Eigen::Index>(logits.size());
  log_probs = Eigen::Map<const Eigen::VectorXf>(logits.data(), actions);
  for (std::size_t w = 0; w < mask.size(); ++w) {
    // Visit only the forbidden bits of each word.
    std::uint64_t forbidden = ~mask[w];
    if (w + 1 == mask.size() && (actions & 63)) forbidden &= (std::uint64_t{1} << (actions & 63)) - 1;
    while (forbidden) {
      log_probs[static_cast<Eigen::Index>(w * 64) + std::countr_zero(forbidden)] = kMinusInf;
      forbidden &= forbidden - 1;
    }
  }
  const float top = log_probs.maxCoeff();
  if (top == kMinusInf) return SoftmaxOutcome::NothingAllowed;
  if (!std::isfinite(top)) return SoftmaxOutcome::NotFinite;
  // Arguments are floored at kExpFloor so exp stays a normal float (a vectorised
  // exp(-inf) yields slow denormals); the floored terms add < 1e-30 to the sum.
  const float lse = top + std::log((log_probs.array() - top).max(kExpFloor).exp().sum());
  log_probs.array() -= lse;  // masked entries stay -inf
  return SoftmaxOutcome::Ok;
}

void throwIfFailed(SoftmaxOutcome outcome, const std::string& sample) {
  if (outcome == SoftmaxOutcome::NothingAllowed) throw std::invalid_argument("maskedLogSoftmax: " + sample + " allows no action");
  if (outcome == SoftmaxOutcome::NotFinite)
    throw std::invalid_argument("maskedLogSoftmax: " + sample + " has a non-finite logit");
}
}  // namespace

// A writable Eigen::Ref is a view: by value, as Eigen advises.
void maskedLogSoftmax(std::span<const float> logits, std::span<const std::uint64_t> mask,
                      Eigen::Ref<Eigen::VectorXf> log_probs) {  // NOLINT(performance-unnecessary-value-param)
  if (log_probs.size() != static_cast<Eigen::Index>(logits.size())) {
    throw std::invalid_argument("maskedLogSoftmax: output size differs from the logits'");
  }
  throwIfFailed(logSoftmaxInto(logits, mask, log_probs), "the sample");
}

void maskedLogSoftmax(const nn::ConstMatrixRef& logits, const ActionMasks* masks, nn::Matrix& log_probs) {
  const Eigen::Index actions = logits.rows(), batch = logits.cols();
  if (masks && (masks->actions() != actions || masks->size() != batch)) {
    throw std::invalid_argument("maskedLogSoftmax: " + std::to_string(masks->size()) + " masks of " +
                                std::to_string(masks->actions()) + " actions for logits of " + std::to_string(actions) + " x " +
                                std::to_string(batch));
  }
  log_probs.resize(actions, batch);
  for (Eigen::Index b = 0; b < batch; ++b) {
    const std::span<const float> column(logits.col(b).data(), static_cast<std::size_t>(actions));
    throwIfFailed(
        logSoftmaxInto(column, masks ? masks->row(static_cast<int>(b)) : std::span<const std::uint64_t>{}, log_probs.col(b)),
        "sample " + std::to_string(b));
  }
}

float entropy(const Eigen::Ref<const Eigen::VectorXf>& log_probs) {
  const auto lp = log_probs.array();
  return -(lp == kMinusInf).select(0.0f, lp.max(kExpFloor).exp() * lp).sum();
}

float klDivergence(const Eigen::Ref<const Eigen::VectorXf>& log_p, const Eigen::Ref<const Eigen::VectorXf>& log_q) {
  const auto p = log_p.array(), q = log_q.array();
  return (p == kMinusInf).select(0.0f, p.max(kExpFloor).exp() * (p - q)).sum();
}

int sampleAction(const Eigen::Ref<const Eigen::VectorXf>& log_probs, std::mt19937_64& rng) {
  const float u = std::uniform_real_distribution<float>(0.0f, 1.0f)(rng);
  float cumulative = 0;
  int last_allowed = -1;
  for (Eigen::Index a = 0; a < log_probs.size(); ++a) {
    if (log_probs[a] == kMinusInf) continue;
    last_allowed = static_cast<int>(a);
    cumulative += std::exp(log_probs[a]);
    if (u < cumulative) return last_allowed;
  }
  return last_allowed;  // rounding left u above the total: the last allowed action
}

int greedyAction(const Eigen::Ref<const Eigen::VectorXf>& log_probs) {
  Eigen::Index best;
  log_probs.maxCoeff(&best);
  return static_cast<int>(best);
}

void addLogProbGradient(const Eigen::Ref<const Eigen::VectorXf>& log_probs, int action, float c,
                        Eigen::Ref<Eigen::VectorXf> d_logits) {
  const auto lp = log_probs.array();
  d_logits.array() -= (lp == kMinusInf).select(0.0f, c * lp.max(kExpFloor).exp());  // masked: exactly 0
  d_logits[action] += c;
}

void addEntropyGradient(const Eigen::Ref<const Eigen::VectorXf>& log_probs, float c, Eigen::Ref<Eigen::VectorXf> d_logits) {
  const float h = entropy(log_probs);
  const auto lp = log_probs.array();
  d_logits.array() -= (lp == kMinusInf).select(0.0f, c * lp.max(kExpFloor).exp() * (lp + h));
}

}  // namespace cbtrl::rl
