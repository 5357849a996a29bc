// TensorBoard scalar event files: the framing, the CRCs and the messages, read
// back by an independent reader (tests/support/tfevents_reader.h).
#include <gtest/gtest.h>

#include <cmath>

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
