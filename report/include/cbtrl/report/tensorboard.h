#pragma once
// Scalar event files that TensorBoard reads (`tensorboard --logdir RUN/tensorboard`),
// written without TensorFlow or protobuf: TFRecord framing (length, masked
// CRC32C of the length, the record, masked CRC32C of the record) around Event
// messages encoded by hand (wall_time, step, file_version, and a Summary with
// one simple_value per scalar).

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>

namespace cbtrl::report {

/// CRC-32C (Castagnoli, reflected 0x82F63B78), as TFRecord uses it.
std::uint32_t crc32c(std::string_view data);
/// TFRecord's masked form: a CRC of data that holds CRCs must not look like one.
std::uint32_t maskedCrc32c(std::string_view data);

class TensorBoardWriter {
 public:
  /// Creates `dir` and a new events.out.tfevents.<unix seconds>[.<n>].cbtrl in it
  /// (never an existing file), starting with the file-version event TensorBoard
  /// expects. With `keep_through_step` (a resumed run: the env steps of its
  /// finished stages) the event files already in `dir` are folded into the new
  /// one: their scalars at steps up to it are copied, the rest (the points of the
  /// attempt that died, which TensorBoard would draw over the new ones) dropped,
  /// and the old files removed. A torn or corrupt record ends what is read of a file.
  explicit TensorBoardWriter(const std::filesystem::path& dir, std::optional<std::int64_t> keep_through_step = std::nullopt);
  /// One scalar at `step` (cbtrl uses env steps). Non-finite values are skipped:
  /// TensorBoard plots NaN as a gap anyway, and an empty metric is not a value.
  void scalar(std::string_view tag, std::int64_t step, double value);
  void flush();
  const std::filesystem::path& path() const { return path_; }

 private:
  void writeRecord(const std::string& event);
  /// Appends the records of an earlier event file at steps <= `step`.
  void copyEventsThrough(const std::filesystem::path& earlier, std::int64_t step);
  std::filesystem::path path_;
  std::ofstream out_;
};

}  // namespace cbtrl::report
