#pragma once
// A reader of TensorBoard scalar event files for the tests, written apart from
// report/src/tensorboard.cpp (its own CRC-32C and protobuf decoding), so that
// a round trip checks the format and not one implementation against itself.

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace cbtrl::test {

struct ScalarEvent {
  double wall_time = 0;
  std::int64_t step = 0;
  std::string file_version;  ///< only in the first event
  std::string tag;           ///< empty for the file-version event
  float value = 0;
};

inline std::uint32_t testCrc32c(const char* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= static_cast<std::uint8_t>(p[i]);
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0x82F63B78u & (0u - (c & 1u)));
  }
  return ~c;
}

inline std::uint32_t testMasked(const char* p, std::size_t n) {
  const std::uint32_t c = testCrc32c(p, n);
  return ((c >> 15) | (c << 17)) + 0xA282EAD8u;
}

class ProtoCursor {
 public:
  ProtoCursor(const char* p, std::size_t n) : p_(p), end_(p + n) {}
  bool done() const { return p_ >= end_; }
  std::uint64_t varint() {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p_ >= end_) throw std::runtime_error("varint past the end");
      const auto b = static_cast<std::uint8_t>(*p_++);
      v |= static_cast<std::uint64_t>(b & 0x7F) << shift;
      if (!(b & 0x80)) return v;
    }
    throw std::runtime_error("varint too long");
  }
  std::string bytes(std::size_t n) {
    if (static_cast<std::size_t>(end_ - p_) < n) throw std::runtime_error("field past the end");
    std::string s(p_, n);
    p_ += n;
    return s;
  }

 private:
  const char* p_;
  const char* end_;
};

inline ScalarEvent decodeEvent(const std::string& data) {
  ScalarEvent e;
  ProtoCursor c(data.data(), data.size());
  while (!c.done()) {
    const std::uint64_t key = c.varint();
    const int field = static_cast<int>(key >> 3), wire = static_cast<int>(key & 7);
    if (field == 1 && wire == 1) {
      const std::string b = c.bytes(8);
      std::memcpy(&e.wall_time, b.data(), 8);
    } else if (field == 2 && wire == 0) {
      e.step = static_cast<std::int64_t>(c.varint());
    } else if (field == 3 && wire == 2) {
      e.file_version = c.bytes(c.varint());
    } else if (field == 5 && wire == 2) {
      const std::string summary = c.bytes(c.varint());
      ProtoCursor s(summary.data(), summary.size());
      if (s.varint() != (1 << 3 | 2)) throw std::runtime_error("Summary without a value");
      const std::string value = s.bytes(s.varint());
      ProtoCursor v(value.data(), value.size());
      while (!v.done()) {
        const std::uint64_t vk = v.varint();
        if (vk == (1 << 3 | 2)) {
          e.tag = v.bytes(v.varint());
        } else if (vk == (2 << 3 | 5)) {
          const std::string b = v.bytes(4);
          std::memcpy(&e.value, b.data(), 4);
        } else {
          throw std::runtime_error("unexpected Summary.Value field " + std::to_string(vk >> 3));
        }
      }
    } else {
      throw std::runtime_error("unexpected Event field " + std::to_string(field));
    }
  }
  return e;
}

/// Every event of a file; throws on a bad frame or CRC.
inline std::vector<ScalarEvent> readEvents(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string all{std::istreambuf_iterator<char>(in), {}};
  std::vector<ScalarEvent> events;
  std::size_t pos = 0;
  auto u32 = [&](std::size_t at) {
    std::uint32_t v;
    std::memcpy(&v, all.data() + at, 4);
    return v;
  };
  while (pos < all.size()) {
    if (all.size() - pos < 12) throw std::runtime_error("torn frame header");
    std::uint64_t length;
    std::memcpy(&length, all.data() + pos, 8);
    if (u32(pos + 8) != testMasked(all.data() + pos, 8)) throw std::runtime_error("bad length CRC");
    if (all.size() - pos - 12 < length + 4) throw std::runtime_error("torn record");
    const std::string data = all.substr(pos + 12, length);
    if (u32(pos + 12 + length) != testMasked(data.data(), data.size())) throw std::runtime_error("bad data CRC");
    events.push_back(decodeEvent(data));
    pos += 12 + length + 4;
  }
  return events;
}

}  // namespace cbtrl::test
