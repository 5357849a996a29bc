#include "cbtrl/training/run_files.h"

#include <cstring>
#include <sstream>
#include <stdexcept>

#include "cbtrl/io/bounded_file.h"

namespace cbtrl::training {

void writeFileAtomically(const std::filesystem::path& path, const std::string& contents) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) throw std::runtime_error("writing " + tmp.string() + " failed");
  }
  std::filesystem::rename(tmp, path);
}

namespace {
constexpr char kMagic[8] = {'C', 'B', 'T', 'R', 'L', 'C', 'K', '1'};
}

void saveNetworks(const std::filesystem::path& path, const std::vector<nn::ParameterSnapshot>& networks) {
  std::string out(kMagic, sizeof(kMagic));
  const auto put64 = [&](std::uint64_t v) { out.append(reinterpret_cast<const char*>(&v), sizeof(v)); };
  put64(networks.size());
  for (const auto& n : networks) {
    const auto bytes = nn::encodeSnapshot(n);
    put64(bytes.size());
    out.append(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  }
  writeFileAtomically(path, out);
}

std::vector<nn::ParameterSnapshot> loadNetworks(const std::filesystem::path& path) {
  std::string data;
  try {
    data = io::readRegularFile(path, io::kMaxCheckpointBytes, "a checkpoint");
  } catch (const io::FileError& error) {
    throw nn::SnapshotError(error.what());
  }
  std::size_t pos = 0;
  const auto need = [&](std::size_t n) {
    if (data.size() - pos < n) throw nn::SnapshotError(path.string() + ": checkpoint truncated at byte " + std::to_string(pos));
  };
  need(sizeof(kMagic));
  if (std::memcmp(data.data(), kMagic, sizeof(kMagic)) != 0) throw nn::SnapshotError(path.string() + ": not a cbtrl checkpoint");
  pos += sizeof(kMagic);
  const auto get64 = [&] {
    need(8);
    std::uint64_t v;
    std::memcpy(&v, data.data() + pos, 8);
    pos += 8;
    return v;
  };
  const std::uint64_t count = get64();
  if (count > 1024) throw nn::SnapshotError(path.string() + ": implausible network count " + std::to_string(count));
  std::vector<nn::ParameterSnapshot> out;
  for (std::uint64_t i = 0; i < count; ++i) {
    const std::uint64_t len = get64();
    need(len);
    try {
      out.push_back(nn::decodeSnapshot({reinterpret_cast<const std::uint8_t*>(data.data() + pos), len}));
    } catch (const nn::SnapshotError& e) {
      throw nn::SnapshotError(path.string() + ": network " + std::to_string(i) + ": " + e.what());
    }
    pos += len;
  }
  if (pos != data.size()) throw nn::SnapshotError(path.string() + ": trailing bytes after the last network");
  return out;
}

CsvWriter::CsvWriter(const std::filesystem::path& path, std::vector<std::string> columns)
    : out_(path, std::ios::trunc), columns_(columns.size()) {
  if (!out_) throw std::runtime_error("cannot write " + path.string());
  for (std::size_t i = 0; i < columns.size(); ++i) out_ << (i ? "," : "") << columns[i];
  out_ << "\n";
  out_.flush();
}

CsvWriter CsvWriter::appending(const std::filesystem::path& path, const std::vector<std::string>& columns) {
  std::ofstream out(path, std::ios::app);
  if (!out) throw std::runtime_error("cannot write " + path.string());
  return CsvWriter(std::move(out), columns.size());
}

void CsvWriter::row(const std::vector<std::string>& values) {
  if (values.size() != columns_) throw std::logic_error("CsvWriter::row: wrong number of values");
  for (std::size_t i = 0; i < values.size(); ++i) out_ << (i ? "," : "") << values[i];
  out_ << "\n";
  out_.flush();
}

std::vector<std::string> splitCsvLine(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  std::vector<std::string> fields;
  for (std::size_t start = 0;;) {
    const std::size_t comma = line.find(',', start);
    fields.emplace_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

std::string formatNumber(double value, int precision) {
  std::ostringstream s;
  s.precision(precision);
  s << value;
  return s.str();
}

}  // namespace cbtrl::training
