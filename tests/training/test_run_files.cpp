// Checkpoints read back: what is not a checkpoint is named, never read without end.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "cbtrl/nn/parameter_snapshot.h"
#include "cbtrl/training/run_files.h"
#include "cbtrl/training/run_tables.h"

using namespace cbtrl;

TEST(RunFiles, ACheckpointThatIsADeviceOrNotACheckpointIsANamedError) {
  try {
    training::loadNetworks("/dev/zero");
    FAIL() << "/dev/zero was read";
  } catch (const nn::SnapshotError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/zero: not a regular file (a checkpoint)"), std::string::npos) << e.what();
  }
  const auto path = std::filesystem::temp_directory_path() / "cbtrl_not_a_checkpoint.ckpt";
  std::ofstream(path) << "hello";
  try {
    training::loadNetworks(path);
    FAIL() << "text was taken for a checkpoint";
  } catch (const nn::SnapshotError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

// A run's table (eval_episodes.csv) read back: cells by column name, and what does
// not fit (a short row, a device, a missing column) named with file and line.
TEST(RunTables, ARunsCsvIsReadByColumnAndWhatDoesNotFitIsNamed) {
  const auto path = std::filesystem::temp_directory_path() / "cbtrl_run_table.csv";
  std::ofstream(path) << "episode,outcome,start_x\n0,success,1.5\n1,failure,-2\n";
  const training::CsvTable t = training::readRunCsv(path);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[1][t.column("outcome")], "failure");
  EXPECT_DOUBLE_EQ(t.number(0, t.column("start_x")), 1.5);
  EXPECT_DOUBLE_EQ(t.number(1, t.column("start_x")), -2.0);
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { (void)t.column("end_x"); }).find("cbtrl_run_table.csv: no column 'end_x'"), std::string::npos);
  EXPECT_NE(
      message([&] { (void)t.number(0, t.column("outcome")); }).find("cbtrl_run_table.csv:2: outcome 'success' is not a number"),
      std::string::npos);
  std::ofstream(path) << "episode,outcome,start_x\n0,success,1.5\n1,failure\n";
  EXPECT_NE(message([&] { training::readRunCsv(path); }).find("cbtrl_run_table.csv:3: 2 cells, the header has 3"),
            std::string::npos);
  EXPECT_NE(message([&] { training::readRunCsv("/dev/zero"); }).find("/dev/zero: not a regular file"), std::string::npos);
  std::filesystem::remove(path);
}
