#pragma once
// Whole-file reads that a bad path cannot turn into a hang or an exhausted memory:
// a FIFO, device or directory is refused before it is opened, and no more than a
// stated number of bytes is ever read (a file that grows while it is read, or a
// /proc file that reports size 0, is bounded too).

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace cbtrl::io {

/// The path and what is wrong with it, e.g. "x.xml: not a regular file (a tree)".
class FileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Size bounds for the kinds of files cbtrl reads whole.
inline constexpr std::uintmax_t kMaxTreeBytes = 16u << 20;        ///< BT XML, each include too
inline constexpr std::uintmax_t kMaxCheckpointBytes = 1u << 30;   ///< a run's networks (the flat warehouse head: 7 MB each)
inline constexpr std::uintmax_t kMaxTextInputBytes = 256u << 20;  ///< action lists and similar text inputs

/// The contents of `path`, a regular file of at most `max_bytes` bytes. `what`
/// names the kind of file in errors ("a tree", "a checkpoint").
std::string readRegularFile(const std::filesystem::path& path, std::uintmax_t max_bytes, std::string_view what);

/// Throws FileError unless `path` is a regular file (not followed into a FIFO or device).
void requireRegularFile(const std::filesystem::path& path, std::string_view what);

}  // namespace cbtrl::io
