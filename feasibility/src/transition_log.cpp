#include "cbtrl/feasibility/transition_log.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <algorithm>
#include <fstream>
#include <string_view>
#include <unordered_map>
#include <type_traits>
#include <vector>

#include "cbtrl/nn/parameter_snapshot.h"

namespace cbtrl::feasibility {

namespace {

constexpr char kMagic[8] = {'C', 'B', 'T', 'R', 'L', 'T', 'L', '1'};
// Version 2 stores each batch's masks as a table of its distinct rows and an index
// per transition (an unmasked 6250-action mask is 98 words: version 1's masks were
// 1.5 KB of every 1.9 KB transition). Version 3 adds the DatasetIdentity after the
// version: a u32 length and that many bytes of "key=value" lines. 1 and 2 are still read.
constexpr std::uint32_t kFormatVersion = 3;
constexpr std::uint32_t kMaxIdentityBytes = 1 << 16;
constexpr std::uint64_t kMaxRecordBytes = std::uint64_t{1} << 31;        // a bad length is not an allocation
constexpr std::size_t kRecordHeader = 12;                                // u64 length + u32 CRC
constexpr std::uint64_t kMaxExpandedMaskWords = std::uint64_t{1} << 27;  // 1 GiB of mask words in memory

// Little-endian encoding of a record's payload.
class Writer {
 public:
  template <class T>
  void put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  template <class T>
  void array(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
    bytes.insert(bytes.end(), p, p + v.size() * sizeof(T));
  }
  // Rows of `words` words: the distinct rows, then one index per row.
  void masks(const std::vector<std::uint64_t>& v, int words) {
    const std::size_t w = static_cast<std::size_t>(std::max(words, 0));
    const std::size_t rows = w == 0 ? 0 : v.size() / w;
    std::unordered_map<std::string_view, std::uint32_t> seen;
    std::vector<std::uint64_t> distinct;
    std::vector<std::uint32_t> index(rows);
    for (std::size_t r = 0; r < rows; ++r) {
      const std::string_view key(reinterpret_cast<const char*>(v.data() + r * w), w * sizeof(std::uint64_t));
      const auto [it, added] = seen.emplace(key, static_cast<std::uint32_t>(seen.size()));
      if (added)
        distinct.insert(distinct.end(), v.begin() + static_cast<std::ptrdiff_t>(r * w),
                        v.begin() + static_cast<std::ptrdiff_t>((r + 1) * w));
      index[r] = it->second;
    }
    put<std::uint64_t>(v.size());
    array(distinct);
    array(index);
  }
  void string(const std::string& s) {
    put<std::uint64_t>(s.size());
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  std::vector<std::uint8_t> bytes;
};

class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size, std::string where) : p_(data), end_(data + size), where_(std::move(where)) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  template <class T>
  void array(std::vector<T>& v) {
    const auto n = get<std::uint64_t>();
    if (n > static_cast<std::uint64_t>(end_ - p_) / sizeof(T)) fail("an array longer than its record");
    v.resize(n);
    if (n > 0) std::memcpy(v.data(), p_, n * sizeof(T));  // data() may be null when empty
    p_ += n * sizeof(T);
  }
  std::string string() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return s;
  }
  void masks(std::vector<std::uint64_t>& v, int words) {
    const auto total = get<std::uint64_t>();
    std::vector<std::uint64_t> distinct;
    std::vector<std::uint32_t> index;
    array(distinct);
    array(index);
    const std::size_t w = static_cast<std::size_t>(std::max(words, 0));
    if (w == 0 ? total != 0 || !index.empty() : total != index.size() * w || distinct.size() % w != 0) {
      fail("a mask table that does not match its rows");
    }
    // Checked before anything is allocated: a few bytes of index must not expand
    // into gigabytes (an actor's batch of 2048 warehouse steps is 1.6 MB of masks).
    if (total > kMaxExpandedMaskWords) fail("a mask table that expands past 1 GiB");
    for (const std::uint32_t row : index) {
      if (static_cast<std::size_t>(row) * w >= distinct.size()) fail("a mask index past its table");
    }
    v.resize(total);
    for (std::size_t r = 0; r < index.size(); ++r) {
      std::copy_n(distinct.begin() + static_cast<std::ptrdiff_t>(index[r] * w), w,
                  v.begin() + static_cast<std::ptrdiff_t>(r * w));
    }
  }
  bool done() const { return p_ == end_; }
  [[noreturn]] void fail(const std::string& why) const { throw TransitionLogError(where_ + ": " + why); }

 private:
  void need(std::uint64_t n) const {
    if (n > static_cast<std::uint64_t>(end_ - p_)) fail("a record shorter than its fields");
  }
  const std::uint8_t* p_;
  const std::uint8_t* end_;
  std::string where_;
};

// A record's payload after `reserved` bytes left for the caller's header.
std::vector<std::uint8_t> encode(const std::string& actor, std::uint64_t sequence, std::uint32_t stage,
                                 const rl::TransitionBatch& b, std::size_t reserved = 0) {
  Writer w;
  w.bytes.reserve(reserved + 64 + actor.size() +
                  b.size() * (4 + 8 + 4 + 4 * 2 * static_cast<std::size_t>(b.observations) + 4 + 4 + 1 + 4 + 4 + 8 * 4) +
                  2 * 8 * b.mask.size() + 256);
  w.bytes.resize(reserved);
  w.string(actor);
  w.put(sequence);
  w.put(stage);
  w.put<std::int32_t>(b.observations);
  w.put<std::int32_t>(b.mask_words);
  rl::forEachArray(b, [&](const char*, const auto& array, rl::ArrayWidth width) {
    if constexpr (std::is_same_v<std::decay_t<decltype(array)>, std::vector<std::uint64_t>>) {
      if (width == rl::ArrayWidth::Mask) return w.masks(array, b.mask_words);
    }
    w.array(array);
  });
  return std::move(w.bytes);
}

LoggedBatch decode(const std::uint8_t* data, std::size_t size, std::uint32_t version, const std::string& where) {
  Reader in(data, size, where);
  LoggedBatch r;
  r.actor = in.string();
  r.sequence = in.get<std::uint64_t>();
  r.stage = in.get<std::uint32_t>();
  rl::TransitionBatch& b = r.batch;
  b.observations = in.get<std::int32_t>();
  b.mask_words = in.get<std::int32_t>();
  rl::forEachArray(b, [&](const char*, auto& array, rl::ArrayWidth width) {
    if constexpr (std::is_same_v<std::decay_t<decltype(array)>, std::vector<std::uint64_t>>) {
      if (width == rl::ArrayWidth::Mask && version > 1) return in.masks(array, b.mask_words);  // version 1: plain words
    }
    in.array(array);
  });
  if (!in.done()) in.fail("bytes left over after the last field");
  return r;
}

void writeAll(int fd, const std::uint8_t* data, std::size_t n, const std::filesystem::path& path) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0 && errno == EINTR) continue;
    if (w < 0) throw TransitionLogError(path.string() + ": write failed: " + std::strerror(errno));
    data += w;
    n -= static_cast<std::size_t>(w);
  }
}

}  // namespace

namespace {

struct ParsedLog {
  std::uint64_t good = 0;  ///< bytes up to the end of the last whole record (0: empty file)
  std::uint64_t size = 0;
  long records = 0;
  std::uint32_t version = kFormatVersion;
  DatasetIdentity identity;
};

std::string encodeIdentity(const DatasetIdentity& id) {
  for (const std::string* s : {&id.environment, &id.observation_transform}) {
    if (s->find_first_of("\n=") != std::string::npos)
      throw std::invalid_argument("DatasetIdentity: '" + *s + "' holds a newline or '='");
  }
  return "environment=" + id.environment + "\nobservations=" + std::to_string(id.observations) +
         "\nactions=" + std::to_string(id.actions) + "\nobservation_transform=" + id.observation_transform + "\n";
}

DatasetIdentity decodeIdentity(const std::string& text, const std::filesystem::path& path) {
  DatasetIdentity id;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = text.find('\n', at);
    const std::string line = text.substr(at, end == std::string::npos ? std::string::npos : end - at);
    at = end == std::string::npos ? text.size() : end + 1;
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) throw TransitionLogError(path.string() + ": header line '" + line + "' is not key=value");
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    const auto number = [&] {
      try {
        std::size_t used = 0;
        const int n = std::stoi(value, &used);
        if (used == value.size() && n >= 0) return n;
      } catch (const std::exception&) {}
      throw TransitionLogError(path.string() + ": header " + key + " is '" + value + "', not a count");
    };
    if (key == "environment")
      id.environment = value;
    else if (key == "observations")
      id.observations = number();
    else if (key == "actions")
      id.actions = number();
    else if (key == "observation_transform")
      id.observation_transform = value;
    // Other keys are a later format's additions: ignored.
  }
  return id;  // an empty environment: written without an identity (unchecked)
}

// Reads the file record by record (never all of it at once: a prior dataset can
// be gigabytes); every whole record goes to `replay`.
ParsedLog parseLog(const std::filesystem::path& path, const std::function<void(LoggedBatch&&)>& replay,
                   const DatasetIdentity& expected) {
  ParsedLog parsed;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return parsed;
  if (!std::filesystem::is_regular_file(path, ec)) throw TransitionLogError(path.string() + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw TransitionLogError(path.string() + ": cannot open for reading");
  parsed.size = std::filesystem::file_size(path, ec);
  if (parsed.size == 0) return parsed;
  char header[sizeof(kMagic) + 4];
  if (parsed.size < sizeof(header) || !in.read(header, sizeof(header)) || std::memcmp(header, kMagic, sizeof(kMagic)) != 0) {
    throw TransitionLogError(path.string() + ": not a cbtrl transition log (bad magic)");
  }
  std::uint32_t version;
  std::memcpy(&version, header + sizeof(kMagic), 4);
  if (version < 1 || version > kFormatVersion) {
    throw TransitionLogError(path.string() + ": transition log format version " + std::to_string(version) +
                             ", this build reads 1 to " + std::to_string(kFormatVersion));
  }
  std::uint64_t good = sizeof(header);
  if (version >= 3) {
    std::uint32_t length = 0;
    if (parsed.size < good + 4 || !in.read(reinterpret_cast<char*>(&length), 4) || length > kMaxIdentityBytes ||
        parsed.size < good + 4 + length) {
      throw TransitionLogError(path.string() + ": the header is cut short or claims " + std::to_string(length) + " bytes");
    }
    std::string text(length, '\0');
    in.read(text.data(), length);
    parsed.identity = decodeIdentity(text, path);
    good += 4 + length;
    if (expected.known()) {
      const std::string differs = identityMismatch(expected, parsed.identity);
      if (!differs.empty()) throw TransitionLogError(path.string() + ": not this run's data: " + differs);
    }
  }
  std::vector<std::uint8_t> payload;
  while (good < parsed.size) {
    const std::uint64_t left = parsed.size - good;
    std::uint8_t record_header[kRecordHeader];
    if (left < kRecordHeader || !in.read(reinterpret_cast<char*>(record_header), kRecordHeader)) break;  // torn header
    std::uint64_t length = 0;
    std::uint32_t crc = 0;
    std::memcpy(&length, record_header, 8);
    std::memcpy(&crc, record_header + 8, 4);
    if (length > kMaxRecordBytes) {
      throw TransitionLogError(path.string() + ": record at offset " + std::to_string(good) + " claims " +
                               std::to_string(length) + " bytes");
    }
    if (left - kRecordHeader < length) break;  // torn payload: the crash happened while appending it
    payload.resize(length);
    if (!in.read(reinterpret_cast<char*>(payload.data()), static_cast<std::streamsize>(length))) break;
    if (nn::crc32(payload) != crc) {
      throw TransitionLogError(path.string() + ": record " + std::to_string(parsed.records) + " at offset " +
                               std::to_string(good) + " fails its CRC check (the file is corrupt; left unchanged)");
    }
    LoggedBatch record =
        decode(payload.data(), payload.size(), version, path.string() + ": record " + std::to_string(parsed.records));
    if (replay) replay(std::move(record));
    ++parsed.records;
    good += kRecordHeader + length;
  }
  parsed.good = good;
  parsed.version = version;
  return parsed;
}

}  // namespace

std::string identityMismatch(const DatasetIdentity& expected, const DatasetIdentity& found) {
  std::string out;
  const auto differ = [&](const char* field, const std::string& e, const std::string& f) {
    if (e == f) return;
    out += (out.empty() ? "" : "; ") + std::string(field) + " is " + (f.empty() ? "unrecorded" : f) + ", not " + e;
  };
  differ("environment", expected.environment, found.environment);
  differ("observations", std::to_string(expected.observations), std::to_string(found.observations));
  differ("actions", std::to_string(expected.actions), std::to_string(found.actions));
  differ("observation_transform", expected.observation_transform, found.observation_transform);
  return out;
}

std::uint64_t readTransitionLog(const std::filesystem::path& path, const std::function<void(LoggedBatch&&)>& replay,
                                long* records, const DatasetIdentity& expected, DatasetIdentity* found) {
  if (!std::filesystem::exists(path)) throw TransitionLogError(path.string() + ": no such transition log");
  const ParsedLog parsed = parseLog(path, replay, expected);
  if (records) *records = parsed.records;
  if (found) *found = parsed.identity;
  return parsed.size - parsed.good;
}

TransitionLog::TransitionLog(const std::filesystem::path& path, const ReplayFn& replay, const DatasetIdentity& identity)
    : path_(path), identity_(identity) {
  const ParsedLog parsed = parseLog(path, replay, identity);
  const bool empty = parsed.size == 0;
  std::uint64_t good = parsed.good;
  records_ = parsed.records;
  dropped_tail_ = parsed.size - parsed.good;
  if (!empty && parsed.version != kFormatVersion) {
    throw TransitionLogError(path.string() + ": a version " + std::to_string(parsed.version) +
                             " log; it can be read (as a prior dataset) but not appended to");
  }
  if (!empty && !identity.known()) identity_ = parsed.identity;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw TransitionLogError(path.string() + ": cannot open for writing: " + std::strerror(errno));
  if (empty) {
    std::vector<std::uint8_t> header(kMagic, kMagic + sizeof(kMagic));
    const auto* v = reinterpret_cast<const std::uint8_t*>(&kFormatVersion);
    header.insert(header.end(), v, v + 4);
    const std::string id = encodeIdentity(identity);
    const auto n = static_cast<std::uint32_t>(id.size());
    const auto* len = reinterpret_cast<const std::uint8_t*>(&n);
    header.insert(header.end(), len, len + 4);
    header.insert(header.end(), id.begin(), id.end());
    if (::ftruncate(fd_, 0) != 0) throw TransitionLogError(path.string() + ": cannot truncate: " + std::strerror(errno));
    writeAll(fd_, header.data(), header.size(), path_);
    good = header.size();
  } else if (dropped_tail_ > 0 && ::ftruncate(fd_, static_cast<off_t>(good)) != 0) {
    throw TransitionLogError(path.string() + ": cannot drop the torn last record: " + std::strerror(errno));
  }
  if (::lseek(fd_, static_cast<off_t>(good), SEEK_SET) < 0) throw TransitionLogError(path.string() + ": cannot seek");
  bytes_ = good;
}

TransitionLog::~TransitionLog() {
  if (fd_ >= 0) {
    ::fdatasync(fd_);
    ::close(fd_);
  }
}

void TransitionLog::append(const LoggedBatch& record) { append(record.actor, record.sequence, record.stage, record.batch); }

void TransitionLog::append(const std::string& actor, std::uint64_t sequence, std::uint32_t stage,
                           const rl::TransitionBatch& batch) {
  // One buffer, one write: a crash leaves at most one torn record at the end.
  std::vector<std::uint8_t> bytes = encode(actor, sequence, stage, batch, kRecordHeader);
  const std::uint64_t length = bytes.size() - kRecordHeader;
  const std::uint32_t crc = nn::crc32(std::span<const std::uint8_t>(bytes).subspan(kRecordHeader));
  std::memcpy(bytes.data(), &length, 8);
  std::memcpy(bytes.data() + 8, &crc, 4);
  writeAll(fd_, bytes.data(), bytes.size(), path_);
  bytes_ += bytes.size();
  ++records_;
}

void TransitionLog::sync() {
  if (::fdatasync(fd_) != 0) throw TransitionLogError(path_.string() + ": fdatasync failed: " + std::strerror(errno));
}

}  // namespace cbtrl::feasibility
