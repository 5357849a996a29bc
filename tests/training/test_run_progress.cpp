// What a restarted learner goes on from: RUN/progress.json (written after each
// finished stage) and a RunRecorder that resumes a run directory, keeping the
// finished stages' metrics rows and summaries and dropping the rest.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cbtrl/training/run_progress.h"
#include "cbtrl/training/run_recorder.h"

using namespace cbtrl;
namespace fs = std::filesystem;

namespace {

training::TrainConfig shortConfig() {
  return training::loadTrainConfig(std::string(CBTRL_SOURCE_DIR) + "/tests/data/cbtrl_short.yaml", {});
}

fs::path freshDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("cbtrl_run_progress_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::string> lines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

void writeText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

training::StepRecord step(std::size_t stage, long controller_steps) {
  training::StepRecord s;
  s.stage = stage;
  s.env_steps = 1000 * static_cast<long>(stage) + controller_steps;
  s.controller_steps = controller_steps;
  s.violations = static_cast<long>(stage);
  s.episodes = {.episodes = 2, .successes = 1, .return_sum = -3.0};
  return s;
}

}  // namespace

TEST(RunProgress, ReadsBackWhatWasWrittenAndNoFileIsNoProgress) {
  const fs::path dir = freshDir("roundtrip");
  const training::TrainConfig config = shortConfig();
  EXPECT_FALSE(training::readRunProgress(dir, config).has_value());
  training::RunProgress p;
  p.stages_done = 1;
  p.env_steps = 16384;
  p.wall_seconds = 2.5;
  p.batches_from_an_earlier_stage = 3;
  p.batches_counted = {{"actor-0", 17}, {"actor-1", 16}};
  training::StageSummary s;
  s.controller = "Safety";
  s.controller_steps = 16384;
  s.env_steps = 16384;
  s.violations = 4;
  s.steps_to_target = -1;
  s.kept_success = 0.5;
  s.kept_at_steps = 8192;
  s.setup_success = 0.25;
  s.setup_episodes = 20;
  p.stages = {s};
  training::writeRunProgress(dir, p);
  const auto back = training::readRunProgress(dir, config);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->stages_done, 1u);
  EXPECT_EQ(back->env_steps, 16384);
  EXPECT_DOUBLE_EQ(back->wall_seconds, 2.5);
  EXPECT_EQ(back->batches_from_an_earlier_stage, 3);
  EXPECT_EQ(back->batches_counted, p.batches_counted);
  ASSERT_EQ(back->stages.size(), 1u);
  EXPECT_EQ(back->stages[0].controller, "Safety");
  EXPECT_EQ(back->stages[0].violations, 4);
  EXPECT_EQ(back->stages[0].kept_at_steps, 8192);
  EXPECT_DOUBLE_EQ(back->stages[0].setup_success, 0.25);
  EXPECT_EQ(back->stages[0].setup_episodes, 20);
  fs::remove_all(dir);
}

TEST(RunProgress, AFileThatIsMalformedOrOfAnotherRunIsANamedError) {
  const fs::path dir = freshDir("bad");
  const training::TrainConfig config = shortConfig();
  auto errorOf = [&](const std::string& text) {
    writeText(dir / "progress.json", text);
    try {
      training::readRunProgress(dir, config);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string file = (dir / "progress.json").string();
  for (const std::string text : {"{", "[]", R"({"stages_done": 1})", R"({"stages_done": "one"})"}) {
    const std::string e = errorOf(text);
    EXPECT_NE(e.find(file), std::string::npos) << text << ": " << e;
    EXPECT_NE(e.find("not a run's progress record"), std::string::npos) << text << ": " << e;
  }
  const std::string stage =
      R"({"controller": "Goal", "controller_steps": 1, "env_steps": 1, "violations": 0, "steps_to_target": -1,
    "final_success": -1, "wall_seconds": 1, "kept_success": -1, "kept_at_steps": -1, "setup_success": -1, "setup_episodes": 0})";
  auto record = [&](int done, const std::string& stages) {
    return R"({"stages_done": )" + std::to_string(done) +
           R"(, "env_steps": 10, "wall_seconds": 1, "batches_from_an_earlier_stage": 0, "batches_counted": {}, "stages": [)" +
           stages + "]}";
  };
  // Stage 0 of this config trains Safety, not Goal.
  EXPECT_NE(errorOf(record(1, stage)).find("stage 0 trained Goal, the config's stage 0 trains Safety"), std::string::npos)
      << errorOf(record(1, stage));
  EXPECT_NE(errorOf(record(3, stage + "," + stage + "," + stage)).find("for a config of 2 stages"), std::string::npos);
  EXPECT_NE(errorOf(record(2, stage)).find("2 stages done and 1 stage summaries"), std::string::npos);
  fs::remove_all(dir);
}

TEST(RunRecorder, AResumedRunKeepsItsFinishedStagesRowsAndSummariesAndDropsTheStageItsPredecessorDiedIn) {
  const fs::path dir = freshDir("resume");
  const training::TrainConfig config = shortConfig();
  training::RunProgress at_stage_end;
  {
    training::RunRecorder first(config, dir, {"x", "y", "vx", "vy"});
    first.record(step(0, 512));
    first.record(step(0, 1024));
    training::StageSummary s0;
    s0.controller = "Safety";
    s0.controller_steps = 1024;
    s0.violations = 7;
    first.endStage(s0);
    at_stage_end = first.progress(1, 1024, 2, {{"actor-0", 2}});
    first.record(step(1, 512));  // the stage the learner dies in
    first.record(step(1, 1024));
  }
  ASSERT_EQ(lines(dir / "metrics.csv").size(), 5u);
  EXPECT_EQ(at_stage_end.stages.size(), 1u);
  EXPECT_EQ(at_stage_end.batches_counted.at("actor-0"), 2u);
  {
    training::RunRecorder resumed(config, dir, {"x", "y", "vx", "vy"}, &at_stage_end);
    EXPECT_GE(resumed.elapsedSeconds(), at_stage_end.wall_seconds) << "the run's wall time goes on";
    const std::vector<std::string> kept = lines(dir / "metrics.csv");
    ASSERT_EQ(kept.size(), 3u) << "the header and stage 0's two rows";
    EXPECT_TRUE(kept[1].starts_with("0,Safety,512,512,"));
    EXPECT_TRUE(kept[2].starts_with("0,Safety,1024,1024,"));
    resumed.record(step(1, 512));
    const training::RunProgress p = resumed.progress(1, 1024, 2);
    ASSERT_EQ(p.stages.size(), 1u);
    EXPECT_EQ(p.stages[0].violations, 7) << "stage 0's summary came back";
  }
  const std::vector<std::string> after = lines(dir / "metrics.csv");
  ASSERT_EQ(after.size(), 4u);
  EXPECT_TRUE(after[3].starts_with("1,Goal,1512,512,")) << after[3];
  // A metrics file that is not a run's is refused, naming it.
  writeText(dir / "metrics.csv", "a,b\n1,2\n");
  try {
    training::RunRecorder bad(config, dir, {"x", "y", "vx", "vy"}, &at_stage_end);
    ADD_FAILURE() << "a foreign metrics.csv was taken";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "metrics.csv").string() + ":1: not the header"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}
