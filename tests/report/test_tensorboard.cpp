// TensorBoard scalar event files: the framing, the CRCs and the messages, read
// back by an independent reader (tests/support/tfevents_reader.h).
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <tuple>

#include "../support/tfevents_reader.h"
#include "cbtrl/report/tensorboard.h"

namespace fs = std::filesystem;

TEST(TensorBoard, Crc32cMatchesTheCastagnoliCheckValue) {
  EXPECT_EQ(cbtrl::report::crc32c("123456789"), 0xE3069283u);
  EXPECT_EQ(cbtrl::report::crc32c(""), 0u);
  EXPECT_EQ(cbtrl::test::testCrc32c("123456789", 9), 0xE3069283u) << "the test's reader agrees";
}

TEST(TensorBoard, ScalarsRoundTripThroughAnIndependentReader) {
  const fs::path dir = fs::temp_directory_path() / ("cbtrl_tb_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::path file;
  {
    cbtrl::report::TensorBoardWriter tb(dir);
    file = tb.path();
    tb.scalar("Goal/episode_return", 2048, 0.25);
    tb.scalar("Goal/episode_return", 4096, -1.5);
    tb.scalar("Move/MoveToItem/success_rate", 1ll << 40, 0.75);
    tb.scalar("Goal/skipped", 5000, std::nan(""));
  }
  EXPECT_EQ(file.parent_path(), dir);
  EXPECT_EQ(file.filename().string().rfind("events.out.tfevents.", 0), 0u) << "TensorBoard finds files by this prefix";
  const auto events = cbtrl::test::readEvents(file);
  ASSERT_EQ(events.size(), 4u) << "the version event and three scalars (NaN skipped)";
  EXPECT_EQ(events[0].file_version, "brain.Event:2");
  EXPECT_GT(events[0].wall_time, 1.7e9);
  EXPECT_EQ(events[1].tag, "Goal/episode_return");
  EXPECT_EQ(events[1].step, 2048);
  EXPECT_FLOAT_EQ(events[1].value, 0.25f);
  EXPECT_EQ(events[2].step, 4096);
  EXPECT_FLOAT_EQ(events[2].value, -1.5f);
  EXPECT_EQ(events[3].tag, "Move/MoveToItem/success_rate");
  EXPECT_EQ(events[3].step, 1ll << 40);
  EXPECT_FLOAT_EQ(events[3].value, 0.75f);
  EXPECT_GE(events[3].wall_time, events[1].wall_time);
  fs::remove_all(dir);
}

namespace {
std::vector<fs::path> eventFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}
}  // namespace

TEST(TensorBoard, AWriterNeverTruncatesAnEarlierFileOfTheSameSecond) {
  const fs::path dir = fs::temp_directory_path() / ("cbtrl_tb_same_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    cbtrl::report::TensorBoardWriter first(dir);
    first.scalar("a", 10, 1.0);
  }
  {
    cbtrl::report::TensorBoardWriter second(dir);  // no resume: the first file stays as it is
    second.scalar("a", 20, 2.0);
  }
  const auto files = eventFiles(dir);
  ASSERT_EQ(files.size(), 2u);
  std::set<std::vector<std::int64_t>> steps;  // of each file
  for (const auto& f : files) {
    std::vector<std::int64_t> of_file;
    for (const auto& e : cbtrl::test::readEvents(f)) of_file.push_back(e.step);
    steps.insert(of_file);
  }
  EXPECT_EQ(steps, (std::set<std::vector<std::int64_t>>{{0, 10}, {0, 20}})) << "each file its version event and its own point";
  fs::remove_all(dir);
}

TEST(TensorBoard, AResumedWriterKeepsThePointsThroughItsStepAndDropsTheDeadAttemptsAndATornTail) {
  const fs::path dir = fs::temp_directory_path() / ("cbtrl_tb_resume_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::path dead;
  {
    cbtrl::report::TensorBoardWriter attempt(dir);
    dead = attempt.path();
    for (int step = 100; step <= 400; step += 100) attempt.scalar("violations/Goal", step, step / 10.0);
    attempt.scalar("charts/stage", 250, 1);
  }
  {
    std::ofstream tail(dead, std::ios::binary | std::ios::app);  // a record its writer died in
    tail.write("\x30\0\0\0\0\0\0\0\x01\x02", 10);
  }
  fs::path resumed;
  {
    cbtrl::report::TensorBoardWriter again(dir, 250);
    resumed = again.path();
    again.scalar("violations/Goal", 300, -3.0);
  }
  EXPECT_NE(resumed, dead);
  ASSERT_EQ(eventFiles(dir), std::vector<fs::path>{resumed}) << "the dead attempt's file is folded in and removed";
  const auto events = cbtrl::test::readEvents(resumed);
  ASSERT_EQ(events.size(), 5u);
  EXPECT_EQ(events[0].file_version, "brain.Event:2");
  std::vector<std::tuple<std::string, std::int64_t, float>> points;
  for (std::size_t i = 1; i < events.size(); ++i) points.emplace_back(events[i].tag, events[i].step, events[i].value);
  EXPECT_EQ(points, (std::vector<std::tuple<std::string, std::int64_t, float>>{{"violations/Goal", 100, 10.f},
                                                                               {"violations/Goal", 200, 20.f},
                                                                               {"charts/stage", 250, 1.f},
                                                                               {"violations/Goal", 300, -3.f}}));
  fs::remove_all(dir);
}

TEST(TensorBoard, AResumedWriterStopsReadingAFileAtACorruptRecord) {
  const fs::path dir = fs::temp_directory_path() / ("cbtrl_tb_corrupt_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::path dead;
  {
    cbtrl::report::TensorBoardWriter attempt(dir);
    dead = attempt.path();
    attempt.scalar("a", 1, 1.0);
    attempt.scalar("a", 2, 2.0);
    attempt.scalar("a", 3, 3.0);
  }
  // Flip a byte inside the second scalar's record, so that its CRC no longer
  // matches: frames are 12 bytes of length and its CRC, the record, 4 of its CRC.
  std::uint64_t version_length = 0;
  {
    std::ifstream in(dead, std::ios::binary);
    in.read(reinterpret_cast<char*>(&version_length), 8);
  }
  const std::uint64_t version_frame = 12 + version_length + 4;
  const std::uint64_t scalar_frame = (fs::file_size(dead) - version_frame) / 3;  // the three are alike
  {
    std::fstream f(dead, std::ios::binary | std::ios::in | std::ios::out);
    const auto at = static_cast<std::streamoff>(version_frame + scalar_frame + 12 + 2);
    f.seekg(at);
    const char byte = static_cast<char>(f.get());
    f.seekp(at);
    f.put(static_cast<char>(~byte));
  }
  ASSERT_THROW(cbtrl::test::readEvents(dead), std::runtime_error) << "the file is corrupt";
  fs::path resumed;
  {
    cbtrl::report::TensorBoardWriter again(dir, 100);
    resumed = again.path();
  }
  const auto events = cbtrl::test::readEvents(resumed);
  ASSERT_EQ(events.size(), 2u) << "the version event and the scalar before the corrupt record; none after it";
  EXPECT_EQ(events[1].step, 1);
  EXPECT_FALSE(fs::exists(dead));
  fs::remove_all(dir);
}
