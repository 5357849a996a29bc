#include "minimize.h"

#include <algorithm>
#include <bit>
#include <unordered_set>

namespace cbtrl::analysis {

namespace {

constexpr int kMaxExactVariables = 16;  // QM on more would be slow and unreadable anyway

std::uint64_t key(const Cube& c) { return (c.care << 32) | c.value; }

bool covers(const Cube& c, std::uint64_t minterm) { return (minterm & c.care) == c.value; }

// Prime implicants of the function given by its minterms over m variables.
std::vector<Cube> primeImplicants(const std::vector<std::uint64_t>& minterms, int m) {
  const std::uint64_t all = (std::uint64_t{1} << m) - 1;
  std::vector<Cube> current;
  current.reserve(minterms.size());
  for (const auto t : minterms) current.push_back({t, all});
  std::vector<Cube> primes;
  while (!current.empty()) {
    std::unordered_set<std::uint64_t> present;
    for (const Cube& c : current) present.insert(key(c));
    std::unordered_set<std::uint64_t> merged;
    std::unordered_set<std::uint64_t> seen_next;
    std::vector<Cube> next;
    for (const Cube& c : current) {
      for (int b = 0; b < m; ++b) {
        const std::uint64_t bit = std::uint64_t{1} << b;
        if (!(c.care & bit)) continue;
        const Cube partner{c.value ^ bit, c.care};
        if (!present.count(key(partner))) continue;
        merged.insert(key(c));
        const Cube joined{c.value & ~bit, c.care & ~bit};
        if (seen_next.insert(key(joined)).second) next.push_back(joined);
      }
    }
    for (const Cube& c : current) {
      if (!merged.count(key(c))) primes.push_back(c);
    }
    current = std::move(next);
  }
  return primes;
}

// Essential primes first, then greedily the prime that covers most; ties go to
// fewer literals, so the printout stays short and deterministic.
std::vector<Cube> cover(const std::vector<Cube>& primes, const std::vector<std::uint64_t>& minterms) {
  std::vector<bool> done(minterms.size(), false);
  std::vector<bool> chosen(primes.size(), false);
  std::vector<Cube> result;
  auto take = [&](std::size_t p) {
    chosen[p] = true;
    result.push_back(primes[p]);
    for (std::size_t i = 0; i < minterms.size(); ++i) {
      if (covers(primes[p], minterms[i])) done[i] = true;
    }
  };
  for (std::size_t i = 0; i < minterms.size(); ++i) {
    if (done[i]) continue;
    std::size_t only = primes.size();
    int n = 0;
    for (std::size_t p = 0; p < primes.size(); ++p) {
      if (covers(primes[p], minterms[i])) {
        only = p;
        ++n;
      }
    }
    if (n == 1 && !chosen[only]) take(only);
  }
  for (;;) {
    std::size_t best = primes.size();
    int best_gain = 0;
    for (std::size_t p = 0; p < primes.size(); ++p) {
      if (chosen[p]) continue;
      int gain = 0;
      for (std::size_t i = 0; i < minterms.size(); ++i) gain += (!done[i] && covers(primes[p], minterms[i]));
      const bool better =
          gain > best_gain || (gain == best_gain && gain > 0 && std::popcount(primes[p].care) < std::popcount(primes[best].care));
      if (better) {
        best = p;
        best_gain = gain;
      }
    }
    if (best_gain == 0) break;
    take(best);
  }
  return result;
}

}  // namespace

std::vector<Cube> minimalSumOfProducts(const BooleanFunction& f) {
  std::vector<int> relevant;
  for (int k = 0; k < f.variables(); ++k) {
    if (f.dependsOn(k)) relevant.push_back(k);
  }
  const int m = static_cast<int>(relevant.size());
  auto expand = [&](std::uint64_t projected) {
    std::uint64_t full = 0;
    for (int j = 0; j < m; ++j) {
      if ((projected >> j) & 1U) full |= std::uint64_t{1} << relevant[j];
    }
    return full;
  };
  std::vector<std::uint64_t> minterms;
  for (std::uint64_t p = 0; p < (std::uint64_t{1} << m); ++p) {
    if (f(expand(p))) minterms.push_back(p);
  }
  std::vector<Cube> projected;
  if (m <= kMaxExactVariables) {
    projected = cover(primeImplicants(minterms, m), minterms);
  } else {
    projected.reserve(minterms.size());
    for (const auto t : minterms) projected.push_back({t, (std::uint64_t{1} << m) - 1});
  }
  std::vector<Cube> cubes;
  cubes.reserve(projected.size());
  for (const Cube& c : projected) cubes.push_back({expand(c.value), expand(c.care)});
  // Short terms first, then by the conditions they mention (in tree order).
  std::sort(cubes.begin(), cubes.end(), [](const Cube& a, const Cube& b) {
    const int na = std::popcount(a.care);
    const int nb = std::popcount(b.care);
    if (na != nb) return na < nb;
    return a.care != b.care ? a.care < b.care : a.value > b.value;
  });
  return cubes;
}

namespace {
std::string formatTerm(const Cube& c, std::span<const std::string> names, int* literals_out) {
  std::string term;
  int literals = 0;
  for (std::size_t k = 0; k < names.size() && k < 64; ++k) {
    const std::uint64_t bit = std::uint64_t{1} << k;
    if (!(c.care & bit)) continue;
    if (literals++ > 0) term += " && ";
    if (!(c.value & bit)) term += "!";
    term += names[k];
  }
  *literals_out = literals;
  return literals == 0 ? "true" : term;
}
}  // namespace

std::string formatSumOfProducts(const std::vector<Cube>& cubes, std::span<const std::string> names) {
  // Literals shared by every term are factored out: "Safe && (A || B)".
  Cube common{0, ~std::uint64_t{0}};
  if (cubes.size() > 1) {
    for (const Cube& c : cubes) common.care &= c.care;
    for (const Cube& c : cubes) common.care &= ~(c.value ^ cubes.front().value);
    common.value = cubes.front().value & common.care;
  } else {
    common.care = 0;
  }
  std::string sum;
  for (std::size_t t = 0; t < cubes.size(); ++t) {
    int literals = 0;
    const std::string term = formatTerm({cubes[t].value & ~common.care, cubes[t].care & ~common.care}, names, &literals);
    if (t > 0) sum += " || ";
    sum += (cubes.size() > 1 && literals > 1) ? "(" + term + ")" : term;
  }
  if (common.care == 0) return sum;
  int literals = 0;
  return formatTerm(common, names, &literals) + " && (" + sum + ")";
}

}  // namespace cbtrl::analysis
