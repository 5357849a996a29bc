#include "cbtrl/rl/policy_head.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Core>

#include "cbtrl/rl/masked_categorical.h"

namespace cbtrl::rl {

ActionFactors::ActionFactors(std::vector<int> sizes) : sizes_(std::move(sizes)) {
  if (sizes_.empty()) throw std::invalid_argument("ActionFactors: at least one factor is needed");
  long product = 1;
  for (const int n : sizes_) {
    if (n < 2) throw std::invalid_argument("ActionFactors: every factor needs at least 2 levels, got " + std::to_string(n));
    offsets_.push_back(outputs_);
    strides_.push_back(static_cast<int>(product));
    outputs_ += n;
    product *= n;
    if (product > (1L << 30)) throw std::invalid_argument("ActionFactors: more than 2^30 joint actions");
  }
  actions_ = static_cast<int>(product);
}

std::string ActionFactors::describe() const {
  std::string s;
  for (const int n : sizes_) {
    if (!s.empty()) s += 'x';
    s += std::to_string(n);
  }
  return s;
}

void ActionFactors::expandSum(std::span<const float> per_level, std::span<float> joint) const {
  if (static_cast<int>(per_level.size()) != outputs_ || static_cast<int>(joint.size()) != actions_) {
    throw std::invalid_argument("ActionFactors::expandSum: " + std::to_string(per_level.size()) + " levels and " +
                                std::to_string(joint.size()) + " joint values for " + describe());
  }
  // First factor fastest: multiply the filled prefix up one factor at a time,
  // writing the highest level first so that level 0 reads the prefix last.
  std::size_t filled = 1;
  joint[0] = 0;
  for (std::size_t d = 0; d < sizes_.size(); ++d) {
    const int n = sizes_[d];
    for (int k = n - 1; k >= 0; --k) {
      const float v = per_level[static_cast<std::size_t>(offsets_[d]) + static_cast<std::size_t>(k)];
      float* dst = joint.data() + static_cast<std::size_t>(k) * filled;
      const float* src = joint.data();
      for (std::size_t i = 0; i < filled; ++i) dst[i] = src[i] + v;
    }
    filled *= static_cast<std::size_t>(n);
  }
}

namespace {

bool allowedIn(std::span<const std::uint64_t> mask, int action) {
  return mask.empty() || ((mask[static_cast<std::size_t>(action) >> 6] >> (action & 63)) & 1U);
}

// One logit per action: the masked log-softmax of masked_categorical.h.
class FlatHead final : public PolicyHead {
 public:
  explicit FlatHead(int actions) : actions_(actions), log_probs_(actions) {
    if (actions < 1) throw std::invalid_argument("flat policy head: needs at least one action");
  }
  int actions() const override { return actions_; }
  int outputs() const override { return actions_; }
  std::string describe() const override { return "flat " + std::to_string(actions_); }

  HeadTerms evaluate(std::span<const float> outputs, std::span<const std::uint64_t> mask, int action) override {
    logSoftmax(outputs, mask);
    if (action < 0 || action >= actions_ || !allowedIn(mask, action)) {
      throw std::invalid_argument("flat policy head: action " + std::to_string(action) + " is out of range or masked");
    }
    action_ = action;
    return {log_probs_[action], entropy(log_probs_)};
  }

  void addGradient(float c_log_prob, float c_entropy, std::span<float> d_outputs) override {
    Eigen::Map<Eigen::VectorXf> d(d_outputs.data(), actions_);
    if (c_log_prob != 0) addLogProbGradient(log_probs_, action_, c_log_prob, d);
    if (c_entropy != 0) addEntropyGradient(log_probs_, c_entropy, d);
  }

  HeadChoice choose(std::span<const float> outputs, std::span<const std::uint64_t> mask, std::mt19937_64& rng,
                    bool greedy) override {
    logSoftmax(outputs, mask);
    const int a = greedy ? greedyAction(log_probs_) : sampleAction(log_probs_, rng);
    return {a, log_probs_[a]};
  }

  std::unique_ptr<PolicyHead> clone() const override { return std::make_unique<FlatHead>(actions_); }

 private:
  void logSoftmax(std::span<const float> outputs, std::span<const std::uint64_t> mask) {
    if (static_cast<int>(outputs.size()) != actions_) {
      throw std::invalid_argument("flat policy head: " + std::to_string(outputs.size()) + " outputs for " +
                                  std::to_string(actions_) + " actions");
    }
    maskedLogSoftmax(outputs, mask, log_probs_);
  }

  int actions_;
  Eigen::VectorXf log_probs_;
  int action_ = 0;
};

}  // namespace

std::unique_ptr<PolicyHead> makeFlatHead(int actions) { return std::make_unique<FlatHead>(actions); }

std::unique_ptr<PolicyHead> makePolicyHead(int actions, const std::vector<int>& factors) {
  if (factors.empty()) return makeFlatHead(actions);
  const ActionFactors f(factors);
  if (f.actions() != actions) {
    throw std::invalid_argument("factored policy head: the factors " + f.describe() + " make " + std::to_string(f.actions()) +
                                " joint actions, the environment has " + std::to_string(actions));
  }
  return makeFactoredHead(f);
}

}  // namespace cbtrl::rl
