#include "cbtrl/rl/transition_batch.h"

#include <cmath>

namespace cbtrl::rl {

std::string TransitionBatch::problem(int expected_observations, int actions, int nodes) const {
  const auto n = action.size();
  const int words = (actions + 63) / 64;
  if (observations != expected_observations) {
    return "observations of " + std::to_string(observations) + " values, expected " + std::to_string(expected_observations);
  }
  if (mask_words != words) return std::to_string(mask_words) + " mask words, expected " + std::to_string(words);
  const auto per = static_cast<std::size_t>(observations), per_mask = static_cast<std::size_t>(mask_words);
  if (env.size() != n || episode.size() != n || node.size() != n || reward.size() != n || flags.size() != n ||
      log_prob.size() != n || value.size() != n || conditions.size() != n || next_conditions.size() != n ||
      policy_version.size() != n || estimator_version.size() != n || obs.size() != n * per || next_obs.size() != n * per ||
      mask.size() != n * per_mask || next_mask.size() != n * per_mask) {
    return "arrays of inconsistent lengths for " + std::to_string(n) + " transitions";
  }
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (!std::isfinite(obs[i]) || !std::isfinite(next_obs[i])) {
      return "transition " + std::to_string(i / per) + " has a non-finite observation value";
    }
  }
  const std::uint64_t tail = actions % 64 ? ~((std::uint64_t{1} << (actions % 64)) - 1) : 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::string at = "transition " + std::to_string(i);
    if (action[i] < 0 || action[i] >= actions) return at + ": action " + std::to_string(action[i]) + " out of range";
    if (!((mask[i * per_mask + static_cast<std::size_t>(action[i]) / 64] >> (action[i] % 64)) & 1U)) {
      return at + ": action " + std::to_string(action[i]) + " is forbidden by its own mask";
    }
    if ((mask[i * per_mask + per_mask - 1] & tail) || (next_mask[i * per_mask + per_mask - 1] & tail)) {
      return at + ": mask bits past the last action";
    }
    if (node[i] < 0 || node[i] > nodes) return at + ": node " + std::to_string(node[i]) + " out of range";
    if (flags[i] & ~(kTerminated | kTruncated | kCut)) return at + ": unknown flag bits";
    if (!std::isfinite(reward[i]) || !std::isfinite(log_prob[i]) || !std::isfinite(value[i])) {
      return at + ": a non-finite reward, log-probability or value";
    }
  }
  return {};
}

void TransitionBatch::clear() {
  env.clear(), episode.clear(), node.clear(), obs.clear(), next_obs.clear(), action.clear(), reward.clear();
  flags.clear(), mask.clear(), next_mask.clear(), log_prob.clear(), value.clear();
  conditions.clear(), next_conditions.clear(), policy_version.clear(), estimator_version.clear();
}

void TransitionBatch::reserve(int n) {
  const auto u = static_cast<std::size_t>(n);
  env.reserve(u), episode.reserve(u), node.reserve(u), action.reserve(u), reward.reserve(u), flags.reserve(u);
  obs.reserve(u * observations), next_obs.reserve(u * observations);
  mask.reserve(u * mask_words), next_mask.reserve(u * mask_words);
  log_prob.reserve(u), value.reserve(u), conditions.reserve(u), next_conditions.reserve(u);
  policy_version.reserve(u), estimator_version.reserve(u);
}

}  // namespace cbtrl::rl
