#pragma once
// How a policy network's outputs define a categorical distribution over the
// actions, restricted to the allowed set of a mask (invalid-action masking, Huang
// & Ontanon 2020): log-probabilities and entropy are over the allowed actions
// only, masked actions are never sampled, and their gradient is exactly 0.
//
// Two heads share one interface:
// - flat: one logit per action;
// - factored ("action branching", Tavakoli et al. 2018): for a mixed-radix product
//   space a = a_0 + n_0 (a_1 + n_1 (a_2 + ...)) the network has one logit per level
//   of each factor, and the joint action's logit is the sum of its levels' logits
//   (the warehouse: 5+5+5+5+5+2 = 27 outputs instead of 6250). Without a mask this
//   is a product of one categorical per factor. Under a mask it is that product
//   restricted to the allowed joint actions and renormalised over them, so a mask
//   that is not itself a product of per-factor sets is honoured exactly (masking
//   each factor on its own would forbid allowed actions or allow forbidden ones).
//
// A head keeps scratch buffers: one instance per thread.

#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

namespace cbtrl::rl {

/// A mixed-radix product action space: a = a_0 + n_0 (a_1 + n_1 (a_2 + ...)),
/// the first factor varying fastest.
class ActionFactors {
 public:
  /// Throws std::invalid_argument unless there is at least one factor and every
  /// factor has at least 2 levels.
  explicit ActionFactors(std::vector<int> sizes);

  int factors() const { return static_cast<int>(sizes_.size()); }
  int size(int d) const { return sizes_[d]; }
  /// Index of factor d's first level among the head's outputs.
  int offset(int d) const { return offsets_[d]; }
  /// Joint actions whose index changes by one when factor d's level does.
  int stride(int d) const { return strides_[d]; }
  int actions() const { return actions_; }
  int outputs() const { return outputs_; }
  int level(int action, int d) const { return action / strides_[d] % sizes_[d]; }
  const std::vector<int>& sizes() const { return sizes_; }
  /// "5x5x5x5x5x2"
  std::string describe() const;
  /// joint[b] = sum_d per_level[offset(d) + level(b, d)] for every joint action b
  /// (outputs() values in, actions() out).
  void expandSum(std::span<const float> per_level, std::span<float> joint) const;

 private:
  std::vector<int> sizes_, offsets_, strides_;
  int actions_ = 1, outputs_ = 0;
};

/// log pi(a|x) and the entropy of pi(.|x), both over the allowed set.
struct HeadTerms {
  float log_prob = 0;
  float entropy = 0;
};

/// An allowed action and its log-probability.
struct HeadChoice {
  int action = 0;
  float log_prob = 0;
};

class PolicyHead {
 public:
  virtual ~PolicyHead() = default;
  virtual int actions() const = 0;
  /// Outputs the policy network must have.
  virtual int outputs() const = 0;
  /// "flat 25", "factored 5x5x5x5x5x2".
  virtual std::string describe() const = 0;

  /// One sample: `outputs` of the network (outputs() values), `mask` of
  /// ceil(actions/64) words (empty: every action allowed), and the action taken,
  /// which the mask must allow. Keeps what addGradient needs. Throws
  /// std::invalid_argument on a mask that allows nothing, a masked or
  /// out-of-range action, or a non-finite output.
  virtual HeadTerms evaluate(std::span<const float> outputs, std::span<const std::uint64_t> mask, int action) = 0;
  /// Adds c_log_prob * d log pi(a|x) / d outputs + c_entropy * dH / d outputs of
  /// the last evaluate() into d_outputs (outputs() values).
  virtual void addGradient(float c_log_prob, float c_entropy, std::span<float> d_outputs) = 0;
  /// An allowed action: sampled, or with `greedy` the most probable one (the
  /// lowest index on ties). Same errors as evaluate().
  virtual HeadChoice choose(std::span<const float> outputs, std::span<const std::uint64_t> mask, std::mt19937_64& rng,
                            bool greedy) = 0;
  /// A head of the same kind with its own scratch.
  virtual std::unique_ptr<PolicyHead> clone() const = 0;
};

std::unique_ptr<PolicyHead> makeFlatHead(int actions);
std::unique_ptr<PolicyHead> makeFactoredHead(const ActionFactors& factors);
/// Empty factors: a flat head over `actions`; else a factored head, whose factors'
/// product must be `actions` (std::invalid_argument naming both otherwise).
std::unique_ptr<PolicyHead> makePolicyHead(int actions, const std::vector<int>& factors);

}  // namespace cbtrl::rl
