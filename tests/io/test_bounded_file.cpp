// Files a user or a disk hands us: devices, FIFOs, directories and oversized
// files are refused with the path, never read until memory or patience runs out.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "cbtrl/io/bounded_file.h"

namespace fs = std::filesystem;
using cbtrl::io::FileError;
using cbtrl::io::readRegularFile;

namespace {
std::string errorOf(const fs::path& p, std::uintmax_t max_bytes) {
  try {
    readRegularFile(p, max_bytes, "a test file");
  } catch (const FileError& e) {
    return e.what();
  }
  return "no error";
}

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("cbtrl_io_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  fs::path p = dir / name;
  fs::remove(p);
  return p;
}
}  // namespace

TEST(BoundedFile, ReadsARegularFileWithinItsBound) {
  const fs::path p = scratch("ok.txt");
  std::ofstream(p, std::ios::binary) << std::string(100000, 'x') << '\0' << "tail";
  const std::string data = readRegularFile(p, 200000, "a test file");
  EXPECT_EQ(data.size(), 100005u);
  EXPECT_EQ(data.substr(100001), "tail");
}

TEST(BoundedFile, DevicesFifosDirectoriesAndMissingFilesAreRefusedByName) {
  EXPECT_EQ(errorOf("/dev/zero", 1 << 20), "/dev/zero: not a regular file (a test file)");
  const fs::path fifo = scratch("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(errorOf(fifo, 1 << 20), fifo.string() + ": not a regular file (a test file)") << "opening it would block";
  EXPECT_EQ(errorOf(fifo.parent_path(), 1 << 20), fifo.parent_path().string() + ": not a regular file (a test file)");
  EXPECT_EQ(errorOf(scratch("absent"), 1 << 20), scratch("absent").string() + ": no such file (a test file)");
}

TEST(BoundedFile, AFileOverItsBoundIsRefusedAndSoIsAProcFileThatReportsSizeZero) {
  const fs::path p = scratch("big.txt");
  std::ofstream(p, std::ios::binary) << std::string(5000, 'x');
  EXPECT_EQ(errorOf(p, 4999), p.string() + ": larger than 4999 bytes, not a test file");
  EXPECT_EQ(readRegularFile(p, 5000, "a test file").size(), 5000u);
  // /proc files are regular with st_size 0: the bound holds while reading.
  ASSERT_EQ(fs::file_size("/proc/self/maps"), 0u);
  EXPECT_EQ(errorOf("/proc/self/maps", 16), "/proc/self/maps: larger than 16 bytes, not a test file");
}
