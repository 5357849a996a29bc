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
  std::string lengths;
  forEachArray(*this, [&](const char* name, const auto& array, ArrayWidth w) {
    const std::size_t expected = n * valuesPerTransition(*this, w);
    if (lengths.empty() && array.size() != expected) {
      lengths = "arrays of inconsistent lengths for " + std::to_string(n) + " transitions: " + name + " has " +
                std::to_string(array.size()) + " values, not " + std::to_string(expected);
    }
  });
  if (!lengths.empty()) return lengths;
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
  forEachArray(*this, [](const char*, auto& array, ArrayWidth) { array.clear(); });
}

void TransitionBatch::reserve(int n) {
  forEachArray(*this, [&](const char*, auto& array, ArrayWidth w) {
    array.reserve(static_cast<std::size_t>(n) * valuesPerTransition(*this, w));
  });
}

}  // namespace cbtrl::rl
