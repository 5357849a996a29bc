#pragma once
// Bit-packed action masks for a batch: bit a of row b says whether action a is
// allowed in sample b. 6250 actions take 98 words a sample, which is also how
// masks travel on the wire.

#include <cstdint>
#include <random>
#include <span>
#include <vector>

namespace cbtrl::rl {

class ActionMasks {
 public:
  ActionMasks() = default;
  /// `count` masks over `actions` actions, all allowed (or all forbidden).
  ActionMasks(int actions, int count, bool allowed = true);

  int actions() const { return actions_; }
  int size() const { return count_; }
  int wordsPerMask() const { return words_; }

  bool allowed(int sample, int action) const {
    return (bits_[static_cast<std::size_t>(sample) * words_ + (action >> 6)] >> (action & 63)) & 1U;
  }
  void set(int sample, int action, bool allowed);
  void setAll(int sample, bool allowed);
  int countAllowed(int sample) const;

  std::span<const std::uint64_t> row(int sample) const;
  std::span<std::uint64_t> row(int sample);
  /// Appends one mask (wordsPerMask() words; bits past actions() must be 0).
  void append(std::span<const std::uint64_t> mask);
  void appendAllAllowed();
  void clear() {
    bits_.clear();
    count_ = 0;
  }
  void reserve(int count) { bits_.reserve(static_cast<std::size_t>(count) * words_); }

  /// Row indices to a new batch (for minibatches).
  ActionMasks gather(std::span<const int> samples) const;

  std::span<const std::uint64_t> bits() const { return bits_; }

 private:
  void clearTail(int sample);
  int actions_ = 0;
  int count_ = 0;
  int words_ = 0;
  std::vector<std::uint64_t> bits_;
};

/// Actions a packed mask allows (`mask` empty: all `actions`).
int allowedCount(std::span<const std::uint64_t> mask, int actions);

/// An action drawn uniformly from those the mask allows (`mask` empty: all), with
/// one draw of `rng`; throws std::invalid_argument when the mask allows none.
int uniformAllowedAction(std::span<const std::uint64_t> mask, int actions, std::mt19937_64& rng);

}  // namespace cbtrl::rl
