// Checkpoints read back: what is not a checkpoint is named, never read without end.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "cbtrl/nn/parameter_snapshot.h"
#include "cbtrl/training/run_files.h"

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
