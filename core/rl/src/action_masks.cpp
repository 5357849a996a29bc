#include "cbtrl/rl/action_masks.h"

#include <bit>
#include <stdexcept>
#include <string>

namespace cbtrl::rl {

ActionMasks::ActionMasks(int actions, int count, bool allowed) : actions_(actions), count_(count), words_((actions + 63) / 64) {
  if (actions <= 0 || count < 0) throw std::invalid_argument("ActionMasks: need a positive number of actions");
  bits_.assign(static_cast<std::size_t>(count) * words_, allowed ? ~std::uint64_t{0} : 0);
  if (allowed) {
    for (int b = 0; b < count; ++b) clearTail(b);
  }
}

void ActionMasks::clearTail(int sample) {
  const int tail = actions_ & 63;
  if (tail) bits_[static_cast<std::size_t>(sample) * words_ + words_ - 1] &= (std::uint64_t{1} << tail) - 1;
}

void ActionMasks::set(int sample, int action, bool allowed) {
  std::uint64_t& w = bits_[static_cast<std::size_t>(sample) * words_ + (action >> 6)];
  const std::uint64_t bit = std::uint64_t{1} << (action & 63);
  w = allowed ? (w | bit) : (w & ~bit);
}

void ActionMasks::setAll(int sample, bool allowed) {
  for (auto& w : row(sample)) w = allowed ? ~std::uint64_t{0} : 0;
  if (allowed) clearTail(sample);
}

int ActionMasks::countAllowed(int sample) const {
  int n = 0;
  for (const auto w : row(sample)) n += std::popcount(w);
  return n;
}

std::span<const std::uint64_t> ActionMasks::row(int sample) const {
  return {bits_.data() + static_cast<std::size_t>(sample) * words_, static_cast<std::size_t>(words_)};
}
std::span<std::uint64_t> ActionMasks::row(int sample) {
  return {bits_.data() + static_cast<std::size_t>(sample) * words_, static_cast<std::size_t>(words_)};
}

void ActionMasks::append(std::span<const std::uint64_t> mask) {
  if (static_cast<int>(mask.size()) != words_) {
    throw std::invalid_argument("ActionMasks::append: mask has " + std::to_string(mask.size()) + " words, expected " +
                                std::to_string(words_));
  }
  const int tail = actions_ & 63;
  if (tail && (mask.back() >> tail) != 0) {
    throw std::invalid_argument("ActionMasks::append: bits set beyond action " + std::to_string(actions_ - 1));
  }
  bits_.insert(bits_.end(), mask.begin(), mask.end());
  ++count_;
}

void ActionMasks::appendAllAllowed() {
  bits_.insert(bits_.end(), words_, ~std::uint64_t{0});
  ++count_;
  clearTail(count_ - 1);
}

ActionMasks ActionMasks::gather(std::span<const int> samples) const {
  ActionMasks out(actions_, 0);
  out.reserve(static_cast<int>(samples.size()));
  for (const int s : samples) {
    const auto r = row(s);
    out.bits_.insert(out.bits_.end(), r.begin(), r.end());
    ++out.count_;
  }
  return out;
}

int allowedCount(std::span<const std::uint64_t> mask, int actions) {
  if (mask.empty()) return actions;
  int n = 0;
  for (const auto w : mask) n += std::popcount(w);
  return n;
}

int uniformAllowedAction(std::span<const std::uint64_t> mask, int actions, std::mt19937_64& rng) {
  const int n = allowedCount(mask, actions);
  if (n == 0) throw std::invalid_argument("uniformAllowedAction: the mask allows no action");
  int k = std::uniform_int_distribution<int>(0, n - 1)(rng);
  if (mask.empty()) return k;
  for (std::size_t w = 0; w < mask.size(); ++w) {
    const int bits = std::popcount(mask[w]);
    if (k >= bits) {
      k -= bits;
      continue;
    }
    std::uint64_t word = mask[w];
    for (; k > 0; --k) word &= word - 1;  // drop the k lowest set bits
    return static_cast<int>(w * 64) + std::countr_zero(word);
  }
  throw std::logic_error("uniformAllowedAction: unreachable");
}

}  // namespace cbtrl::rl
