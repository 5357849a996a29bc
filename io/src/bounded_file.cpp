#include "cbtrl/io/bounded_file.h"

#include <fstream>

namespace cbtrl::io {

namespace {
std::string sizeText(std::uintmax_t bytes) {
  if (bytes >= (1u << 20) && bytes % (1u << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
  return std::to_string(bytes) + " bytes";
}
}  // namespace

void requireRegularFile(const std::filesystem::path& path, std::string_view what) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw FileError(path.string() + ": no such file (" + std::string(what) + ")");
  if (!std::filesystem::is_regular_file(status)) {
    throw FileError(path.string() + ": not a regular file (" + std::string(what) + ")");
  }
}

std::string readRegularFile(const std::filesystem::path& path, std::uintmax_t max_bytes, std::string_view what) {
  requireRegularFile(path, what);
  const std::string too_large = path.string() + ": larger than " + sizeText(max_bytes) + ", not " + std::string(what);
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > max_bytes) throw FileError(too_large);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path.string() + ": cannot be read (" + std::string(what) + ")");
  std::string data;
  data.reserve(ec ? 0 : static_cast<std::size_t>(size));
  char chunk[1 << 16];
  while (in.read(chunk, sizeof(chunk)) || in.gcount() > 0) {
    data.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (data.size() > max_bytes) throw FileError(too_large);
  }
  if (in.bad()) throw FileError(path.string() + ": read error (" + std::string(what) + ")");
  return data;
}

}  // namespace cbtrl::io
