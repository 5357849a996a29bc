// The live view's page in a real browser: headless Chromium (Debian's package)
// loads the page of a finished short run and its DOM holds the tree, the curves,
// the feasibility map's mask and the evaluation; its screenshot is written.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "../support/run_command.h"
#include "cbtrl/training/train_config.h"
#include "cbtrl/training/trainer.h"
#include "cbtrl/view/live_server.h"

namespace fs = std::filesystem;

namespace {

std::string chromium() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"}) {
    if (fs::exists(p)) return p;
  }
  return {};
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST(LivePage, ChromiumDrawsTheTreeTheCurvesTheMaskAndTheEvaluationOfAFinishedRun) {
  const std::string browser = chromium();
  if (browser.empty()) GTEST_SKIP() << "Chromium is not installed (bash scripts/install-deps.sh installs it)";
  const fs::path dir = fs::temp_directory_path() / ("cbtrl_page_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  auto config = cbtrl::training::loadTrainConfig(
      std::string(CBTRL_SOURCE_DIR) + "/tests/data/cbtrl_short.yaml",
      {"stages[0].steps=3072", "stages[1].steps=3072", "evaluation.every=1024", "evaluation.episodes=2",
       "evaluation.final_episodes=4", "ppo.epochs=2", "feasibility.pretrain_updates=200", "feasibility.updates_per_collect=5"});
  cbtrl::training::Trainer(config, dir).run();

  cbtrl::view::ServeOptions o;
  o.port = 0;
  cbtrl::view::LiveServer server(dir, o);
  const std::string flags =
      " --headless --no-sandbox --disable-gpu --hide-scrollbars --user-data-dir=" + (dir / "chromium").string() +
      " --virtual-time-budget=8000 ";
  const auto dom = cbtrl::testing::runCommand(browser + flags + "--dump-dom " + server.url());
  ASSERT_EQ(dom.exit_code, 0) << dom.err;
  const std::string& d = dom.out;

  // The tree: every node of goal_reach_2d.xml, the action nodes with their progression index.
  EXPECT_EQ(count(d, "class=\"bt-node"), 5) << d.substr(0, 3000);
  for (const char* name : {"Root", "StaySafe", "Safe", "Safety", "Goal"}) {
    EXPECT_NE(d.find(std::string("data-name=\"") + name + "\""), std::string::npos) << name;
  }
  EXPECT_NE(d.find("data-progression-index=\"2\""), std::string::npos);
  EXPECT_NE(d.find("<code>Safe &amp;&amp; !AtGoal</code>"), std::string::npos) << "Omega_2 in the regions table";
  // The curves: a path per stage with the points of metrics.csv (each path: class, d, stroke, data-series, data-points).
  int curves = 0;
  for (auto at = d.find("class=\"curve\" d=\"M"); at != std::string::npos; at = d.find("class=\"curve\" d=\"M", at + 1)) {
    ++curves;
    const auto points = d.find("data-points=\"", at);
    ASSERT_NE(points, std::string::npos);
    EXPECT_GE(std::atoi(d.c_str() + points + 13), 2) << d.substr(at, 200);
  }
  EXPECT_GE(curves, 4) << "return and violations of two stages at least";
  EXPECT_NE(d.find("data-series=\"Goal: C2\""), std::string::npos) << "violations labelled by the stage's constraint";
  // The feasibility map's mask at the default state: 25 accelerations, each allowed or not.
  EXPECT_EQ(count(d, "class=\"mask-cell "), 25);
  EXPECT_NE(d.find("estimator of node 2, version"), std::string::npos);
  // The evaluation table of eval.json.
  EXPECT_NE(d.find("cbtrl (masked)"), std::string::npos);

  const fs::path shot = dir / "live-view.png";
  const auto s =
      cbtrl::testing::runCommand(browser + flags + "--window-size=1400,1500 --screenshot=" + shot.string() + " " + server.url());
  ASSERT_EQ(s.exit_code, 0) << s.err;
  std::ifstream png(shot, std::ios::binary);
  unsigned char header[24] = {};
  png.read(reinterpret_cast<char*>(header), sizeof header);
  ASSERT_TRUE(png) << shot;
  EXPECT_EQ(std::string(reinterpret_cast<char*>(header) + 1, 3), "PNG");
  const auto be32 = [&](int at) { return (header[at] << 24) | (header[at + 1] << 16) | (header[at + 2] << 8) | header[at + 3]; };
  EXPECT_EQ(be32(16), 1400);
  EXPECT_EQ(be32(20), 1500);
  EXPECT_GT(fs::file_size(shot), 40000u) << "a page of drawings, not a blank one";
  server.stop();
  fs::remove_all(dir);
}
