#pragma once
// The masked categorical distribution of invalid-action masking (Huang & Ontanon
// 2020): masked logits are replaced by -inf, so masked actions have probability 0;
// log-probabilities and entropy are over the allowed set; and the gradient of
// anything through a masked logit is exactly 0.
//
// Logits are actions x batch (one sample a column). A null mask allows everything.

#include <cstdint>
#include <random>
#include <span>

#include "cbtrl/nn/matrix.h"
#include "cbtrl/rl/action_masks.h"

namespace cbtrl::rl {

/// log pi(a|x) for every action and sample; masked entries are -inf. A sample with
/// no allowed action is an error (std::invalid_argument naming it).
void maskedLogSoftmax(const nn::ConstMatrixRef& logits, const ActionMasks* masks, nn::Matrix& log_probs);
/// One sample: `mask` of ceil(actions/64) words, empty: all allowed.
void maskedLogSoftmax(std::span<const float> logits, std::span<const std::uint64_t> mask, Eigen::Ref<Eigen::VectorXf> log_probs);

/// Entropy of one column of log-probabilities, over the allowed actions.
float entropy(const Eigen::Ref<const Eigen::VectorXf>& log_probs);

/// KL(p || q) of two columns of log-probabilities over the same mask.
float klDivergence(const Eigen::Ref<const Eigen::VectorXf>& log_p, const Eigen::Ref<const Eigen::VectorXf>& log_q);

/// Samples an action from a column of log-probabilities (never a masked one).
int sampleAction(const Eigen::Ref<const Eigen::VectorXf>& log_probs, std::mt19937_64& rng);
/// The most probable allowed action (lowest index on ties).
int greedyAction(const Eigen::Ref<const Eigen::VectorXf>& log_probs);

/// Adds to d_logits (column b) c * d log pi(a|x) / d logits = c * (onehot(a) - p);
/// masked entries stay untouched (their gradient is 0).
void addLogProbGradient(const Eigen::Ref<const Eigen::VectorXf>& log_probs, int action, float c,
                        Eigen::Ref<Eigen::VectorXf> d_logits);
/// Adds c * dH/d logits = c * (-p * (log p + H)) over the allowed entries.
void addEntropyGradient(const Eigen::Ref<const Eigen::VectorXf>& log_probs, float c, Eigen::Ref<Eigen::VectorXf> d_logits);

}  // namespace cbtrl::rl
