#pragma once
// Files of a run directory. Writes are atomic (a temporary file, then rename),
// so that a crash never leaves a half-written checkpoint or summary behind.

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "cbtrl/nn/parameter_snapshot.h"

namespace cbtrl::training {

void writeFileAtomically(const std::filesystem::path& path, const std::string& contents);

/// Several networks in one checkpoint file: magic "CBTRLCK1", count, then each
/// snapshot's bytes (length-prefixed, CRC-checked by the snapshot format).
void saveNetworks(const std::filesystem::path& path, const std::vector<nn::ParameterSnapshot>& networks);
/// Throws nn::SnapshotError naming the file on anything malformed.
std::vector<nn::ParameterSnapshot> loadNetworks(const std::filesystem::path& path);

/// A CSV file with a fixed header, flushed row by row so that progress survives a crash.
class CsvWriter {
 public:
  CsvWriter(const std::filesystem::path& path, std::vector<std::string> columns);
  /// Goes on writing rows after those already in `path` (whose header is `columns`: a
  /// resumed run; the caller has checked it).
  static CsvWriter appending(const std::filesystem::path& path, const std::vector<std::string>& columns);
  /// One value per column, already formatted.
  void row(const std::vector<std::string>& values);

 private:
  CsvWriter(std::ofstream out, std::size_t columns) : out_(std::move(out)), columns_(columns) {}
  std::ofstream out_;
  std::size_t columns_;
};

/// One line of a CsvWriter file as its fields ("a,,b" is three; a trailing '\r' is
/// dropped). CsvWriter writes no quotes, so none are read.
std::vector<std::string> splitCsvLine(std::string_view line);

std::string formatNumber(double value, int precision = 6);

}  // namespace cbtrl::training
