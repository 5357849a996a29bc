#include "cbtrl/feasibility/transition_log.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <type_traits>
#include <vector>

#include "cbtrl/nn/parameter_snapshot.h"

namespace cbtrl::feasibility {

namespace {

constexpr char kMagic[8] = {'C', 'B', 'T', 'R', 'L', 'T', 'L', '1'};
constexpr std::uint32_t kFormatVersion = 1;
constexpr std::uint64_t kMaxRecordBytes = std::uint64_t{1} << 31;  // a bad length is not an allocation
constexpr std::size_t kRecordHeader = 12;                          // u64 length + u32 CRC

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

std::vector<std::uint8_t> encode(const LoggedBatch& r) {
  Writer w;
  w.string(r.actor);
  w.put(r.sequence);
  w.put(r.stage);
  const rl::TransitionBatch& b = r.batch;
  w.put<std::int32_t>(b.observations);
  w.put<std::int32_t>(b.mask_words);
  w.array(b.env);
  w.array(b.episode);
  w.array(b.node);
  w.array(b.obs);
  w.array(b.next_obs);
  w.array(b.action);
  w.array(b.reward);
  w.array(b.flags);
  w.array(b.mask);
  w.array(b.next_mask);
  w.array(b.log_prob);
  w.array(b.value);
  w.array(b.conditions);
  w.array(b.next_conditions);
  w.array(b.policy_version);
  w.array(b.estimator_version);
  return std::move(w.bytes);
}

LoggedBatch decode(const std::uint8_t* data, std::size_t size, const std::string& where) {
  Reader in(data, size, where);
  LoggedBatch r;
  r.actor = in.string();
  r.sequence = in.get<std::uint64_t>();
  r.stage = in.get<std::uint32_t>();
  rl::TransitionBatch& b = r.batch;
  b.observations = in.get<std::int32_t>();
  b.mask_words = in.get<std::int32_t>();
  in.array(b.env);
  in.array(b.episode);
  in.array(b.node);
  in.array(b.obs);
  in.array(b.next_obs);
  in.array(b.action);
  in.array(b.reward);
  in.array(b.flags);
  in.array(b.mask);
  in.array(b.next_mask);
  in.array(b.log_prob);
  in.array(b.value);
  in.array(b.conditions);
  in.array(b.next_conditions);
  in.array(b.policy_version);
  in.array(b.estimator_version);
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
};

// Parses the whole file; every whole record goes to `replay`.
ParsedLog parseLog(const std::filesystem::path& path, const std::function<void(LoggedBatch&&)>& replay) {
  std::vector<std::uint8_t> contents;
  if (std::filesystem::exists(path)) {
    std::ifstream in(path, std::ios::binary);
    contents.assign(std::istreambuf_iterator<char>(in), {});
  }
  ParsedLog parsed;
  parsed.size = contents.size();
  if (contents.empty()) return parsed;
  if (contents.size() < sizeof(kMagic) + 4 || std::memcmp(contents.data(), kMagic, sizeof(kMagic)) != 0) {
    throw TransitionLogError(path.string() + ": not a cbtrl transition log (bad magic)");
  }
  std::uint32_t version;
  std::memcpy(&version, contents.data() + sizeof(kMagic), 4);
  if (version != kFormatVersion) {
    throw TransitionLogError(path.string() + ": transition log format version " + std::to_string(version) +
                             ", this build reads " + std::to_string(kFormatVersion));
  }
  std::uint64_t good = sizeof(kMagic) + 4;
  while (good < contents.size()) {
    const std::uint64_t left = contents.size() - good;
    std::uint64_t length = 0;
    std::uint32_t crc = 0;
    if (left < kRecordHeader) break;  // torn header
    std::memcpy(&length, contents.data() + good, 8);
    std::memcpy(&crc, contents.data() + good + 8, 4);
    if (length > kMaxRecordBytes) {
      throw TransitionLogError(path.string() + ": record at offset " + std::to_string(good) + " claims " +
                               std::to_string(length) + " bytes");
    }
    if (left - kRecordHeader < length) break;  // torn payload: the crash happened while appending it
    const std::uint8_t* payload = contents.data() + good + kRecordHeader;
    if (nn::crc32({payload, static_cast<std::size_t>(length)}) != crc) {
      throw TransitionLogError(path.string() + ": record " + std::to_string(parsed.records) + " at offset " +
                               std::to_string(good) + " fails its CRC check (the file is corrupt; left unchanged)");
    }
    LoggedBatch record = decode(payload, length, path.string() + ": record " + std::to_string(parsed.records));
    if (replay) replay(std::move(record));
    ++parsed.records;
    good += kRecordHeader + length;
  }
  parsed.good = good;
  return parsed;
}

}  // namespace

std::uint64_t readTransitionLog(const std::filesystem::path& path, const std::function<void(LoggedBatch&&)>& replay,
                                long* records) {
  if (!std::filesystem::exists(path)) throw TransitionLogError(path.string() + ": no such transition log");
  const ParsedLog parsed = parseLog(path, replay);
  if (records) *records = parsed.records;
  return parsed.size - parsed.good;
}

TransitionLog::TransitionLog(const std::filesystem::path& path, const ReplayFn& replay) : path_(path) {
  const ParsedLog parsed = parseLog(path, replay);
  const bool empty = parsed.size == 0;
  std::uint64_t good = parsed.good;
  records_ = parsed.records;
  dropped_tail_ = parsed.size - parsed.good;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw TransitionLogError(path.string() + ": cannot open for writing: " + std::strerror(errno));
  if (empty) {
    std::vector<std::uint8_t> header(kMagic, kMagic + sizeof(kMagic));
    const auto* v = reinterpret_cast<const std::uint8_t*>(&kFormatVersion);
    header.insert(header.end(), v, v + 4);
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

void TransitionLog::append(const LoggedBatch& record) {
  const std::vector<std::uint8_t> payload = encode(record);
  std::uint8_t header[kRecordHeader];
  const std::uint64_t length = payload.size();
  const std::uint32_t crc = nn::crc32(payload);
  std::memcpy(header, &length, 8);
  std::memcpy(header + 8, &crc, 4);
  // One buffer, one write: a crash leaves at most one torn record at the end.
  std::vector<std::uint8_t> bytes(header, header + kRecordHeader);
  bytes.insert(bytes.end(), payload.begin(), payload.end());
  writeAll(fd_, bytes.data(), bytes.size(), path_);
  bytes_ += bytes.size();
  ++records_;
}

void TransitionLog::sync() {
  if (::fdatasync(fd_) != 0) throw TransitionLogError(path_.string() + ": fdatasync failed: " + std::strerror(errno));
}

}  // namespace cbtrl::feasibility
