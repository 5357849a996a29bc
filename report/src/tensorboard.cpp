#include "cbtrl/report/tensorboard.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <vector>

namespace cbtrl::report {

namespace {
// TensorBoard finds event files by this prefix.
constexpr std::string_view kEventFilePrefix = "events.out.tfevents.";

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
std::uint32_t readU32(const char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// The step of an Event and whether it is the file-version event; nullopt if the
// bytes are not an Event this writer could have written (fields 1, 2, 3, 5 only).
struct EventHead {
  std::int64_t step = 0;
  bool file_version = false;
};
std::optional<EventHead> readEventHead(std::string_view data) {
  EventHead head;
  std::size_t at = 0;
  auto readVarint = [&](std::uint64_t& v) {
    v = 0;
    for (int shift = 0; shift < 64 && at < data.size(); shift += 7) {
      const auto b = static_cast<std::uint8_t>(data[at++]);
      v |= static_cast<std::uint64_t>(b & 0x7F) << shift;
      if (!(b & 0x80)) return true;
    }
    return false;
  };
  while (at < data.size()) {
    std::uint64_t key = 0, v = 0;
    if (!readVarint(key)) return std::nullopt;
    const std::uint64_t field = key >> 3, wire = key & 7;
    if (field == 1 && wire == 1) {
      if (data.size() - at < 8) return std::nullopt;
      at += 8;
    } else if (field == 2 && wire == 0) {
      if (!readVarint(v)) return std::nullopt;
      head.step = static_cast<std::int64_t>(v);
    } else if ((field == 3 || field == 5) && wire == 2) {
      if (!readVarint(v) || v > data.size() - at) return std::nullopt;
      at += v;
      head.file_version = head.file_version || field == 3;
    } else {
      return std::nullopt;
    }
  }
  return head;
}

// A new file in dir: the seconds of its creation, and a count if that name is taken
// (a learner restarted within the second must not truncate its predecessor's file).
std::filesystem::path freshEventFile(const std::filesystem::path& dir) {
  const std::string stem = std::string(kEventFilePrefix) + std::to_string(static_cast<long long>(unixSeconds()));
  std::filesystem::path path = dir / (stem + ".cbtrl");
  for (int n = 1; std::filesystem::exists(path); ++n) path = dir / (stem + "." + std::to_string(n) + ".cbtrl");
  return path;
}

// Where a file stands among a directory's: its creation second, then its count.
std::pair<long long, long long> creationOrder(const std::filesystem::path& file) {
  const std::string name = file.filename().string().substr(kEventFilePrefix.size());
  std::pair<long long, long long> order{0, 0};
  std::size_t at = 0;
  for (long long* part : {&order.first, &order.second}) {
    const std::size_t end = name.find('.', at);
    if (end == std::string::npos) break;
    try {
      *part = std::stoll(name.substr(at, end - at));
    } catch (const std::exception&) {
      break;  // not a number: the host name of another writer, or "cbtrl"
    }
    at = end + 1;
  }
  return order;
}

constexpr std::uint64_t kMaxRecordBytes = 1 << 20;  // a scalar event is under 200 bytes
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

TensorBoardWriter::TensorBoardWriter(const std::filesystem::path& dir, std::optional<std::int64_t> keep_through_step) {
  std::filesystem::create_directories(dir);
  std::vector<std::filesystem::path> earlier;
  if (keep_through_step) {
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      if (entry.is_regular_file() && entry.path().filename().string().starts_with(kEventFilePrefix))
        earlier.push_back(entry.path());
    }
    std::sort(earlier.begin(), earlier.end(), [](const auto& a, const auto& b) {
      return creationOrder(a) < creationOrder(b);  // the points stay in the order they were written
    });
  }
  path_ = freshEventFile(dir);
  out_.open(path_, std::ios::binary | std::ios::trunc);
  if (!out_) throw std::runtime_error(path_.string() + ": cannot write the TensorBoard event file");
  std::string first = event(unixSeconds(), 0);
  lengthDelimited(first, 3, "brain.Event:2");
  writeRecord(first);
  for (const auto& file : earlier) copyEventsThrough(file, *keep_through_step);
  // Only once the kept points are in the new file do the old ones go.
  out_.flush();
  if (!out_) throw std::runtime_error(path_.string() + ": write failed");
  for (const auto& file : earlier) std::filesystem::remove(file);
}

void TensorBoardWriter::copyEventsThrough(const std::filesystem::path& earlier, std::int64_t step) {
  std::ifstream in(earlier, std::ios::binary);
  if (!in) throw std::runtime_error(earlier.string() + ": cannot read the TensorBoard event file");
  std::string frame(12, '\0'), data;
  while (in.read(frame.data(), 12)) {
    std::uint64_t length;
    std::memcpy(&length, frame.data(), 8);
    if (readU32(frame.data() + 8) != maskedCrc32c(std::string_view(frame.data(), 8)) || length > kMaxRecordBytes) break;
    data.resize(length + 4);
    if (!in.read(data.data(), static_cast<std::streamsize>(data.size()))) break;  // torn by its writer's death
    const std::string_view record(data.data(), length);
    if (readU32(data.data() + length) != maskedCrc32c(record)) break;
    const std::optional<EventHead> head = readEventHead(record);
    if (!head) break;
    if (head->file_version || head->step > step) continue;
    writeRecord(std::string(record));
  }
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
