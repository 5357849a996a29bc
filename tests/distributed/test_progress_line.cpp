// The launcher's progress line: an actor whose statistics stopped is named as
// silent instead of counted, and the rate is over the last interval.
#include <gtest/gtest.h>

#include "cbtrl/distributed/progress_line.h"
#include "cbtrl/training/train_config.h"

using namespace cbtrl;

namespace {
transport::ProcessStats actor(const std::string& id, std::uint64_t steps) {
  transport::ProcessStats s;
  s.process = id;
  s.env_steps = steps;
  return s;
}
}  // namespace

TEST(ProgressLine, AnActorUnheardForMoreThanThreeSecondsIsNamedSilentAndTheRateIsTheLastIntervals) {
  training::TrainConfig config;
  config.stages.push_back({});
  config.stages[0].controller = "Safety";
  distributed::ProgressLine progress(config, 2);
  std::map<std::string, transport::ProcessStats> all{{"actor-0", actor("actor-0", 1000)}, {"actor-1", actor("actor-1", 1000)}};
  progress.heard("actor-0", 0.0);
  progress.heard("actor-1", 0.0);
  EXPECT_NE(progress.line(all, 1.0).find("starting  actors 2/2 at 0 env steps/s"),
            std::string::npos);  // nothing to compare with yet
  // actor-1 stops (SIGSTOP, a cut link): its last statistics stay, it is not heard again.
  all["actor-0"] = actor("actor-0", 3000);
  progress.heard("actor-0", 2.0);
  const std::string second = progress.line(all, 2.0);
  EXPECT_NE(second.find("actors 2/2 at 2000 env steps/s"), std::string::npos) << second;
  all["actor-0"] = actor("actor-0", 5000);
  progress.heard("actor-0", 5.0);
  const std::string line = progress.line(all, 5.0);
  EXPECT_NE(line.find("actors 1/2 (actor-1 silent 5 s) at 666 env steps/s"), std::string::npos) << line;
  // A finished actor has sent its last statistics: not silent.
  all["actor-1"].finished = true;
  progress.heard("actor-0", 8.5);
  const std::string last = progress.line(all, 9.0);
  EXPECT_NE(last.find("actors 2/2 at 0 env steps/s"), std::string::npos) << last;
}
