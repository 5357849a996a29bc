#pragma once
// Scalar event files that TensorBoard reads (`tensorboard --logdir RUN/tensorboard`),
// written without TensorFlow or protobuf: TFRecord framing (length, masked
// CRC32C of the length, the record, masked CRC32C of the record) around Event
// messages encoded by hand (wall_time, step, file_version, and a Summary with
// one simple_value per scalar).

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace cbtrl::report {

/// CRC-32C (Castagnoli, reflected 0x82F63B78), as TFRecord uses it.
std::uint32_t crc32c(std::string_view data);
/// TFRecord's masked form: a CRC of data that holds CRCs must not look like one.
std::uint32_t maskedCrc32c(std::string_view data);

class TensorBoardWriter {
 public:
  /// Creates `dir` and events.out.tfevents.<unix seconds>.cbtrl in it, starting
  /// with the file-version event TensorBoard expects.
  explicit TensorBoardWriter(const std::filesystem::path& dir);
  /// One scalar at `step` (cbtrl uses env steps). Non-finite values are skipped:
  /// TensorBoard plots NaN as a gap anyway, and an empty metric is not a value.
  void scalar(std::string_view tag, std::int64_t step, double value);
  void flush();
  const std::filesystem::path& path() const { return path_; }

 private:
  void writeRecord(const std::string& event);
  std::filesystem::path path_;
  std::ofstream out_;
};

}  // namespace cbtrl::report
