// violations.csv: one row per violation event, and the launcher's merge of the
// actors' files.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <unistd.h>

#include "cbtrl/training/violation_log.h"

using namespace cbtrl;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<actors::EpisodeRecord> episodeWithViolations(int n) {
  actors::EpisodeRecord e;
  e.id = 7;
  for (int k = 0; k < n; ++k) {
    actors::ViolationEvent v;
    v.step = 10 + k;
    v.node = "Goal";
    v.action = 21;
    v.mask_fallback = k == 0;
    v.blamed = {"Safe"};
    v.observation = {17.5f, 2.99f};
    e.violation_events.push_back(v);
  }
  return {e};
}

}  // namespace

TEST(ViolationLog, WritesARowPerEventAndTheLauncherMergesTheActorsFilesUnderOneHeader) {
  const fs::path dir = fs::temp_directory_path() / ("cbtrl_violation_log_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    training::ViolationLog none(dir / "actors" / "actor-2_violations.csv", {"x", "y"}, "actor-2");
    none.record(1, "Goal", 100, {actors::EpisodeRecord{}});
    EXPECT_EQ(none.rows(), 0);
    training::ViolationLog a(dir / "actors" / "actor-0_violations.csv", {"x", "y"}, "actor-0");
    a.record(1, "Goal", 512, episodeWithViolations(2));
    training::ViolationLog b(dir / "actors" / "actor-1_violations.csv", {"x", "y"}, "actor-1");
    b.record(1, "Goal", 1024, episodeWithViolations(1));
    EXPECT_EQ(a.rows(), 2);
  }
  EXPECT_FALSE(fs::exists(dir / "actors" / "actor-2_violations.csv")) << "no violation, no file";
  EXPECT_EQ(slurp(dir / "actors" / "actor-1_violations.csv"),
            "actor,stage,controller,env_steps,episode,step,node,action,mask_fallback,blamed,obs_x,obs_y\n"
            "actor-1,1,Goal,1024,7,10,Goal,21,1,Safe,17.5,2.99\n");
  EXPECT_EQ(training::mergeViolationLogs(dir / "actors", dir / "violations.csv"), 3);
  const std::string merged = slurp(dir / "violations.csv");
  EXPECT_EQ(merged.rfind("actor,stage,", 0), 0u);
  EXPECT_EQ(merged.find("actor,stage,", 1), std::string::npos) << "one header";
  EXPECT_LT(merged.find("actor-0,1,Goal,512,7,11,"), merged.find("actor-1,"));

  // A file whose columns differ is named, and no merged file is made from a mix.
  std::ofstream(dir / "actors" / "actor-3_violations.csv") << "actor,stage\nactor-3,1\n";
  try {
    training::mergeViolationLogs(dir / "actors", dir / "violations.csv");
    ADD_FAILURE() << "a differing header must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("actor-3_violations.csv"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "violations.csv"));
  // A rerun into the same directory starts without the old file.
  training::ViolationLog again(dir / "actors" / "actor-0_violations.csv", {"x", "y"}, "actor-0");
  EXPECT_FALSE(fs::exists(dir / "actors" / "actor-0_violations.csv"));
  fs::remove_all(dir);
}
