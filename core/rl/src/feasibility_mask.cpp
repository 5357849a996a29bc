#include "cbtrl/rl/feasibility_mask.h"

#include <algorithm>
#include <bit>
#include <stdexcept>

namespace cbtrl::rl {

namespace {
void checkSize(std::span<const float> q, std::span<std::uint64_t> mask) {
  if (mask.size() != (q.size() + 63) / 64) throw std::invalid_argument("feasibility mask: wrong number of mask words");
  if (q.empty()) throw std::invalid_argument("feasibility mask: no actions");
}
}  // namespace

MaskOutcome feasibilityMask(std::span<const float> q, float threshold, std::span<std::uint64_t> mask) {
  checkSize(q, mask);
  // Word by word, branch-free (this runs for every masked step of 6250 actions).
  MaskOutcome out;
  const std::size_t n = q.size();
  for (std::size_t w = 0; w < mask.size(); ++w) {
    const std::size_t begin = w * 64, end = std::min(n, begin + 64);
    std::uint64_t bits = 0;
    for (std::size_t a = begin; a < end; ++a) bits |= static_cast<std::uint64_t>(q[a] >= threshold) << (a - begin);
    mask[w] = bits;
    out.allowed += std::popcount(bits);
  }
  if (out.allowed == 0) {
    const auto best = static_cast<std::size_t>(std::max_element(q.begin(), q.end()) - q.begin());  // the first largest
    mask[best >> 6] |= std::uint64_t{1} << (best & 63);
    out.allowed = 1;
    out.fallback = true;
  }
  return out;
}

MaskOutcome intersectFeasibilityMask(std::span<const float> q, float threshold, std::span<std::uint64_t> mask) {
  checkSize(q, mask);
  MaskOutcome out;
  int best = -1;
  for (std::size_t a = 0; a < q.size(); ++a) {
    std::uint64_t& w = mask[a >> 6];
    const std::uint64_t bit = std::uint64_t{1} << (a & 63);
    if (!(w & bit)) continue;
    if (best < 0 || q[a] > q[best]) best = static_cast<int>(a);
    if (q[a] >= threshold) {
      ++out.allowed;
    } else {
      w &= ~bit;
    }
  }
  if (best < 0) throw std::invalid_argument("feasibility mask: the incoming mask allows no action");
  if (out.allowed == 0) {
    mask[static_cast<std::size_t>(best) >> 6] |= std::uint64_t{1} << (best & 63);
    out.allowed = 1;
    out.fallback = true;
  }
  return out;
}

}  // namespace cbtrl::rl
