#include "cbtrl/analysis/boolean_function.h"

#include <bit>
#include <stdexcept>

#include "minimize.h"

namespace cbtrl::analysis {

namespace {
// Truth-table column of x_k inside one 64-bit word, for k < 6.
constexpr std::uint64_t kVariablePattern[6] = {
    0xAAAAAAAAAAAAAAAAULL, 0xCCCCCCCCCCCCCCCCULL, 0xF0F0F0F0F0F0F0F0ULL,
    0xFF00FF00FF00FF00ULL, 0xFFFF0000FFFF0000ULL, 0xFFFFFFFF00000000ULL,
};
}  // namespace

BooleanFunction::BooleanFunction(int variables, bool value) : variables_(variables) {
  if (variables < 0 || variables > kMaxVariables) {
    throw std::invalid_argument("BooleanFunction: " + std::to_string(variables) + " variables; the analysis supports at most " +
                                std::to_string(kMaxVariables));
  }
  index_mask_ = (std::uint64_t{1} << variables) - 1;
  const std::size_t bits = std::size_t{1} << variables;
  words_.assign((bits + 63) / 64, value ? ~std::uint64_t{0} : 0);
  clearUnusedBits();
}

BooleanFunction BooleanFunction::variable(int variables, int k) {
  if (k < 0 || k >= variables) throw std::invalid_argument("BooleanFunction::variable: index out of range");
  BooleanFunction f(variables, false);
  for (std::size_t w = 0; w < f.words_.size(); ++w) {
    if (k < 6) {
      f.words_[w] = kVariablePattern[k];
    } else {
      f.words_[w] = ((w >> (k - 6)) & 1U) ? ~std::uint64_t{0} : 0;
    }
  }
  f.clearUnusedBits();
  return f;
}

void BooleanFunction::clearUnusedBits() {
  if (variables_ < 6) words_[0] &= (std::uint64_t{1} << (std::size_t{1} << variables_)) - 1;
}

void BooleanFunction::checkSameArity(const BooleanFunction& other) const {
  if (variables_ != other.variables_) {
    throw std::logic_error("BooleanFunction: combining functions of different numbers of variables");
  }
}

BooleanFunction& BooleanFunction::operator&=(const BooleanFunction& other) {
  checkSameArity(other);
  for (std::size_t w = 0; w < words_.size(); ++w) words_[w] &= other.words_[w];
  return *this;
}

BooleanFunction& BooleanFunction::operator|=(const BooleanFunction& other) {
  checkSameArity(other);
  for (std::size_t w = 0; w < words_.size(); ++w) words_[w] |= other.words_[w];
  return *this;
}

BooleanFunction operator&(const BooleanFunction& a, const BooleanFunction& b) {
  BooleanFunction r = a;
  r &= b;
  return r;
}

BooleanFunction operator|(const BooleanFunction& a, const BooleanFunction& b) {
  BooleanFunction r = a;
  r |= b;
  return r;
}

BooleanFunction operator~(const BooleanFunction& a) {
  BooleanFunction r = a;
  for (auto& w : r.words_) w = ~w;
  r.clearUnusedBits();
  return r;
}

bool BooleanFunction::isFalse() const {
  for (const auto w : words_) {
    if (w != 0) return false;
  }
  return true;
}

bool BooleanFunction::isTrue() const { return (~*this).isFalse(); }

bool BooleanFunction::implies(const BooleanFunction& other) const {
  checkSameArity(other);
  for (std::size_t w = 0; w < words_.size(); ++w) {
    if (words_[w] & ~other.words_[w]) return false;
  }
  return true;
}

bool BooleanFunction::dependsOn(int k) const {
  const std::uint64_t bit = std::uint64_t{1} << k;
  for (std::uint64_t v = 0; v <= index_mask_; ++v) {
    if ((v & bit) == 0 && (*this)(v) != (*this)(v | bit)) return true;
  }
  return false;
}

std::uint64_t BooleanFunction::count() const {
  std::uint64_t n = 0;
  for (const auto w : words_) n += static_cast<std::uint64_t>(std::popcount(w));
  return n;
}

std::string BooleanFunction::toString(std::span<const std::string> names) const {
  if (static_cast<int>(names.size()) < variables_) {
    throw std::logic_error("BooleanFunction::toString: fewer names than variables");
  }
  if (isFalse()) return "false";
  if (isTrue()) return "true";
  return formatSumOfProducts(minimalSumOfProducts(*this), names);
}

}  // namespace cbtrl::analysis
