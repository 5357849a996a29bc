#pragma once
// Transitions as actors produce them and as they travel (later: on DDS): one
// struct of arrays per batch, hundreds of steps a batch. Everything a learner or
// the feasibility trainer needs is in it: the mask the actor used and its
// behaviour log-probability, and the condition bits of x and x' from which the
// labels l_i of any convergence set can be recomputed.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace cbtrl::rl {

enum TransitionFlag : std::uint8_t {
  kTerminated = 1,  ///< the episode ended in x' (absorbing: no bootstrap)
  kTruncated = 2,   ///< the time limit ended the episode (bootstrap from x')
  kCut = 4,         ///< control passed to another node at x' (bootstrap from x')
};

struct TransitionBatch {
  int observations = 0;  ///< values per observation
  int mask_words = 0;    ///< 64-bit words per action mask

  std::vector<std::uint32_t> env;      ///< environment slot of the producing actor
  std::vector<std::uint64_t> episode;  ///< episode id, unique per actor
  std::vector<std::int32_t> node;      ///< 1-based progression index of the acting node; 0: none
  std::vector<float> obs, next_obs;    ///< normalised observations, size() x observations
  std::vector<std::int32_t> action;
  std::vector<float> reward;                               ///< the acting set-up's reward (penalties included)
  std::vector<std::uint8_t> flags;                         ///< TransitionFlag bits
  std::vector<std::uint64_t> mask;                         ///< size() x mask_words: what the actor allowed at x
  std::vector<std::uint64_t> next_mask;                    ///< what that node would allow at x' (DQN's bootstrap)
  std::vector<float> log_prob;                             ///< behaviour log-probability (PPO); 0 for DQN
  std::vector<float> value;                                ///< V(x) when acting (PPO); 0 otherwise
  std::vector<std::uint64_t> conditions, next_conditions;  ///< condition bits of x and x' (tree order)
  std::vector<std::uint64_t> policy_version, estimator_version;

  int size() const { return static_cast<int>(action.size()); }
  std::span<const float> observation(int i) const {
    return {obs.data() + static_cast<std::size_t>(i) * observations, static_cast<std::size_t>(observations)};
  }
  std::span<const float> nextObservation(int i) const {
    return {next_obs.data() + static_cast<std::size_t>(i) * observations, static_cast<std::size_t>(observations)};
  }
  std::span<const std::uint64_t> maskOf(int i) const {
    return {mask.data() + static_cast<std::size_t>(i) * mask_words, static_cast<std::size_t>(mask_words)};
  }
  std::span<const std::uint64_t> nextMaskOf(int i) const {
    return {next_mask.data() + static_cast<std::size_t>(i) * mask_words, static_cast<std::size_t>(mask_words)};
  }
  bool terminated(int i) const { return flags[i] & kTerminated; }
  /// What makes this batch unusable for an environment of `observations` values and
  /// `actions` actions in a tree of `nodes` action nodes, or empty if nothing: arrays
  /// of inconsistent lengths, other sizes, an action out of range or forbidden by its
  /// own mask, a node index out of range, unknown flag bits, or a non-finite
  /// observation, reward, log-probability or value. Receivers check it before
  /// anything is stored or learned.
  std::string problem(int observations, int actions, int nodes) const;
  /// The segment of one environment's steps ends here (for GAE).
  bool segmentEnds(int i) const { return flags[i] != 0; }
  void clear();
  void reserve(int n);
};

/// How many values an array of a TransitionBatch holds per transition.
enum class ArrayWidth { One, Observation, Mask };

/// Calls f(name, array, width) for each per-transition array of `b` (a batch or a
/// const batch), in the order of the struct, of the transition log and of the IDL.
/// The one list of the arrays: clear(), reserve(), problem()'s length check and the
/// transition log walk it; a new field is added here and in the IDL.
template <class Batch, class F>
void forEachArray(Batch& b, F&& f) {
  f("env", b.env, ArrayWidth::One);
  f("episode", b.episode, ArrayWidth::One);
  f("node", b.node, ArrayWidth::One);
  f("obs", b.obs, ArrayWidth::Observation);
  f("next_obs", b.next_obs, ArrayWidth::Observation);
  f("action", b.action, ArrayWidth::One);
  f("reward", b.reward, ArrayWidth::One);
  f("flags", b.flags, ArrayWidth::One);
  f("mask", b.mask, ArrayWidth::Mask);
  f("next_mask", b.next_mask, ArrayWidth::Mask);
  f("log_prob", b.log_prob, ArrayWidth::One);
  f("value", b.value, ArrayWidth::One);
  f("conditions", b.conditions, ArrayWidth::One);
  f("next_conditions", b.next_conditions, ArrayWidth::One);
  f("policy_version", b.policy_version, ArrayWidth::One);
  f("estimator_version", b.estimator_version, ArrayWidth::One);
}

/// Values per transition of an array of that width in `b`.
inline std::size_t valuesPerTransition(const TransitionBatch& b, ArrayWidth w) {
  return w == ArrayWidth::Observation ? static_cast<std::size_t>(b.observations)
         : w == ArrayWidth::Mask      ? static_cast<std::size_t>(b.mask_words)
                                      : 1;
}

}  // namespace cbtrl::rl
