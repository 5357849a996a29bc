#pragma once
// A network's parameters as they travel on the wire and into checkpoints: one
// contiguous float vector, a version number, and a shape signature that says what
// network the numbers belong to.

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace cbtrl::nn {

struct ParameterSnapshot {
  std::uint64_t version = 0;
  std::string signature;  ///< e.g. "mlp 37-256t-256t-6250i" (see Mlp::signature)
  std::vector<float> values;
};

/// Bad bytes or a snapshot that does not fit: says what and where.
class SnapshotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Self-describing little-endian bytes: magic, format version, version, signature,
/// count, values, CRC-32 of all before it.
std::vector<std::uint8_t> encodeSnapshot(const ParameterSnapshot& snapshot);
/// Throws SnapshotError on a wrong magic or format version, truncation, a CRC
/// mismatch, or a non-finite value.
ParameterSnapshot decodeSnapshot(std::span<const std::uint8_t> bytes);

/// CRC-32 (IEEE 802.3), also used by checkpoint files.
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

}  // namespace cbtrl::nn
