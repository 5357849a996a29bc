// The suite's short form of a fuzz target (without libFuzzer): every seed file,
// then seeded mutations of them (bit flips, byte changes, cuts, repeats,
// splices of two seeds), through LLVMFuzzerTestOneInput. A finding aborts, so
// ctest fails on it under the sanitizer build. Deterministic for a seed.
//   fuzz_X [--mutations N] [--seed S] [--max-len L] FILE_OR_DIR...
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "fuzz_target.h"

namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes readFile(const std::filesystem::path& p, std::size_t max_len) {
  std::ifstream in(p, std::ios::binary);
  Bytes b(max_len);
  in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(max_len));
  b.resize(static_cast<std::size_t>(in.gcount()));
  return b;
}

Bytes mutate(const std::vector<Bytes>& seeds, std::mt19937_64& rng, std::size_t max_len) {
  auto pick = [&](std::size_t n) { return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  Bytes b = seeds[pick(seeds.size())];
  const int edits = 1 + static_cast<int>(pick(8));
  // Bytes the formats give meaning to: delimiters, digits, and the bounds of integers.
  static const std::uint8_t kInteresting[] = {0,   1,   0x7f, 0x80, 0xff, '<', '>', '/', '"',  '=', ':', '-', '[',
                                              ']', '{', '}',  '!',  '&',  '|', '(', ')', '\n', ' ', '9', 'e'};
  for (int k = 0; k < edits; ++k) {
    switch (pick(7)) {
      case 0:  // flip a bit
        if (!b.empty()) b[pick(b.size())] ^= static_cast<std::uint8_t>(1U << pick(8));
        break;
      case 1:  // an interesting byte
        if (!b.empty()) b[pick(b.size())] = kInteresting[pick(sizeof(kInteresting))];
        break;
      case 2: {  // cut a range
        if (b.empty()) break;
        const std::size_t at = pick(b.size()), n = std::min(b.size() - at, 1 + pick(64));
        b.erase(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(at + n));
        break;
      }
      case 3: {  // repeat a range
        if (b.empty()) break;
        const std::size_t at = pick(b.size()), n = std::min(b.size() - at, 1 + pick(64));
        const Bytes part(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(at + n));
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(pick(b.size() + 1)), part.begin(), part.end());
        break;
      }
      case 4:  // truncate
        b.resize(pick(b.size() + 1));
        break;
      case 5: {  // an integer field's extremes, little-endian
        if (b.size() < 4) break;
        const std::size_t at = pick(b.size() - 3);
        const std::uint32_t v = pick(2) ? 0xffffffffU : static_cast<std::uint32_t>(1U << pick(32));
        for (int i = 0; i < 4; ++i) b[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
        break;
      }
      default: {  // splice in a part of another seed
        const Bytes& other = seeds[pick(seeds.size())];
        if (other.empty()) break;
        const std::size_t at = pick(other.size()), n = std::min(other.size() - at, 1 + pick(256));
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(pick(b.size() + 1)), other.begin() + static_cast<std::ptrdiff_t>(at),
                 other.begin() + static_cast<std::ptrdiff_t>(at + n));
      }
    }
  }
  if (b.size() > max_len) b.resize(max_len);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  long mutations = 1000;
  std::uint64_t seed = 1;
  std::size_t max_len = 1 << 20;
  std::vector<std::filesystem::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--mutations" || a == "--seed" || a == "--max-len") && i + 1 < argc) {
      const std::string v = argv[++i];
      if (a == "--mutations")
        mutations = std::stol(v);
      else if (a == "--seed")
        seed = std::stoull(v);
      else
        max_len = std::stoul(v);
    } else {
      inputs.emplace_back(a);
    }
  }
  std::vector<Bytes> seeds;
  for (const auto& p : inputs) {
    if (std::filesystem::is_directory(p)) {
      std::vector<std::filesystem::path> files;
      for (const auto& e : std::filesystem::recursive_directory_iterator(p)) {
        if (e.is_regular_file()) files.push_back(e.path());
      }
      std::sort(files.begin(), files.end());  // a directory's order is not stable
      for (const auto& f : files) seeds.push_back(readFile(f, max_len));
    } else if (std::filesystem::is_regular_file(p)) {
      seeds.push_back(readFile(p, max_len));
    } else {
      std::fprintf(stderr, "%s: no such file or directory\n", p.c_str());
      return 2;
    }
  }
  if (seeds.empty()) {
    std::fprintf(stderr, "usage: %s [--mutations N] [--seed S] [--max-len L] FILE_OR_DIR...\n", argv[0]);
    return 2;
  }
  for (const Bytes& s : seeds) LLVMFuzzerTestOneInput(s.data(), s.size());
  std::mt19937_64 rng(seed);
  for (long i = 0; i < mutations; ++i) {
    const Bytes b = mutate(seeds, rng, max_len);
    LLVMFuzzerTestOneInput(b.data(), b.size());
  }
  std::printf("%zu seeds and %ld mutations: no finding\n", seeds.size(), mutations);
  return 0;
}
