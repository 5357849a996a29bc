#include "cbtrl/nn/parameter_snapshot.h"

#include <array>
#include <bit>
#include <cmath>
#include <cstring>

namespace cbtrl::nn {

namespace {

constexpr std::array<char, 8> kMagic = {'C', 'B', 'T', 'R', 'L', 'P', 'V', '1'};
constexpr std::uint32_t kFormatVersion = 1;

std::array<std::uint32_t, 256> makeCrcTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1U) ? 0xEDB88320U ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

template <class T>
void put(std::vector<std::uint8_t>& out, T value) {
  // Little-endian on every host we build for (x86-64, aarch64); static_assert it.
  static_assert(std::endian::native == std::endian::little);
  const std::size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &value, sizeof(T));
}

class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    T value;
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  void need(std::size_t n, const char* what) const {
    if (bytes_.size() - pos_ < n) {
      throw SnapshotError(std::string("parameter snapshot truncated at byte ") + std::to_string(pos_) + " (reading " + what +
                          ")");
    }
  }
  const std::uint8_t* here() const { return bytes_.data() + pos_; }
  void skip(std::size_t n) { pos_ += n; }
  std::size_t pos() const { return pos_; }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
};

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  static const auto table = makeCrcTable();
  crc = ~crc;
  for (const std::uint8_t b : bytes) crc = table[(crc ^ b) & 0xFFU] ^ (crc >> 8);
  return ~crc;
}

std::vector<std::uint8_t> encodeSnapshot(const ParameterSnapshot& s) {
  std::vector<std::uint8_t> out;
  out.reserve(64 + s.signature.size() + 4 * s.values.size());
  out.resize(kMagic.size());
  std::memcpy(out.data(), kMagic.data(), kMagic.size());
  put(out, kFormatVersion);
  put(out, s.version);
  put(out, static_cast<std::uint32_t>(s.signature.size()));
  const std::size_t sig_at = out.size();
  out.resize(sig_at + s.signature.size());
  std::memcpy(out.data() + sig_at, s.signature.data(), s.signature.size());
  put(out, static_cast<std::uint64_t>(s.values.size()));
  const std::size_t values_at = out.size();
  out.resize(values_at + 4 * s.values.size());
  if (!s.values.empty()) std::memcpy(out.data() + values_at, s.values.data(), 4 * s.values.size());
  put(out, crc32(out));
  return out;
}

ParameterSnapshot decodeSnapshot(std::span<const std::uint8_t> bytes) {
  Reader r(bytes);
  r.need(kMagic.size(), "magic");
  if (std::memcmp(r.here(), kMagic.data(), kMagic.size()) != 0) {
    throw SnapshotError("not a cbtrl parameter snapshot (bad magic)");
  }
  r.skip(kMagic.size());
  const auto format = r.get<std::uint32_t>("format version");
  if (format != kFormatVersion) {
    throw SnapshotError("parameter snapshot format version " + std::to_string(format) + " is not supported (expected " +
                        std::to_string(kFormatVersion) + ")");
  }
  ParameterSnapshot s;
  s.version = r.get<std::uint64_t>("version");
  const auto sig_len = r.get<std::uint32_t>("signature length");
  r.need(sig_len, "signature");
  s.signature.assign(reinterpret_cast<const char*>(r.here()), sig_len);
  r.skip(sig_len);
  const auto count = r.get<std::uint64_t>("value count");
  if (count > (bytes.size() - r.pos()) / 4) r.need(bytes.size(), "values");  // throws with position
  s.values.resize(count);
  if (count > 0) std::memcpy(s.values.data(), r.here(), 4 * count);  // an empty vector's data() may be null
  r.skip(4 * count);
  const std::size_t body = r.pos();
  const auto stored = r.get<std::uint32_t>("checksum");
  if (crc32(bytes.subspan(0, body)) != stored) throw SnapshotError("parameter snapshot checksum mismatch (corrupt data)");
  if (r.pos() != bytes.size()) throw SnapshotError("parameter snapshot has trailing bytes");
  for (std::size_t i = 0; i < s.values.size(); ++i) {
    if (!std::isfinite(s.values[i])) throw SnapshotError("parameter " + std::to_string(i) + " is not finite");
  }
  return s;
}

}  // namespace cbtrl::nn
