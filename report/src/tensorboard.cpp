#include "cbtrl/report/tensorboard.h"

#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace cbtrl::report {

namespace {
constexpr std::array<std::uint32_t, 256> makeCrcTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0x82F63B78u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}
constexpr auto kCrcTable = makeCrcTable();

// Protocol-buffer wire format, the few pieces an Event needs.
void varint(std::string& out, std::uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<char>((v & 0x7F) | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
}
template <class T>
void littleEndian(std::string& out, T v) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &v, sizeof(T));  // x86-64 and aarch64 are little-endian
  out.append(bytes, sizeof(T));
}
void lengthDelimited(std::string& out, int field, std::string_view bytes) {
  varint(out, static_cast<std::uint64_t>(field) << 3 | 2);
  varint(out, bytes.size());
  out.append(bytes);
}
double unixSeconds() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }
// Event { double wall_time = 1; int64 step = 2; string file_version = 3; Summary summary = 5; }
std::string event(double wall_time, std::int64_t step) {
  std::string e;
  varint(e, 1 << 3 | 1);
  littleEndian(e, wall_time);
  varint(e, 2 << 3 | 0);
  varint(e, static_cast<std::uint64_t>(step));
  return e;
}
}  // namespace

std::uint32_t crc32c(std::string_view data) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (const char ch : data) c = kCrcTable[(c ^ static_cast<std::uint8_t>(ch)) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::uint32_t maskedCrc32c(std::string_view data) {
  const std::uint32_t c = crc32c(data);
  return ((c >> 15) | (c << 17)) + 0xA282EAD8u;
}

TensorBoardWriter::TensorBoardWriter(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  path_ = dir / ("events.out.tfevents." + std::to_string(static_cast<long long>(unixSeconds())) + ".cbtrl");
  out_.open(path_, std::ios::binary | std::ios::trunc);
  if (!out_) throw std::runtime_error(path_.string() + ": cannot write the TensorBoard event file");
  std::string first = event(unixSeconds(), 0);
  lengthDelimited(first, 3, "brain.Event:2");
  writeRecord(first);
}

void TensorBoardWriter::scalar(std::string_view tag, std::int64_t step, double value) {
  if (!std::isfinite(value)) return;
  // Summary.Value { string tag = 1; float simple_value = 2; }
  std::string v;
  lengthDelimited(v, 1, tag);
  varint(v, 2 << 3 | 5);
  littleEndian(v, static_cast<float>(value));
  std::string summary;  // Summary { repeated Value value = 1; }
  lengthDelimited(summary, 1, v);
  std::string e = event(unixSeconds(), step);
  lengthDelimited(e, 5, summary);
  writeRecord(e);
}

void TensorBoardWriter::flush() { out_.flush(); }

void TensorBoardWriter::writeRecord(const std::string& data) {
  std::string header;
  littleEndian(header, static_cast<std::uint64_t>(data.size()));
  std::string frame = header;
  littleEndian(frame, maskedCrc32c(header));
  frame += data;
  littleEndian(frame, maskedCrc32c(data));
  out_.write(frame.data(), static_cast<std::streamsize>(frame.size()));
  if (!out_) throw std::runtime_error(path_.string() + ": write failed");
}

}  // namespace cbtrl::report
