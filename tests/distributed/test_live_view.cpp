// `cbtrl launch --serve 0`: while the distributed run goes, its live view answers
// on loopback with every process's status (steps/s, versions, lag, the active node
// of each actor slot), the tree and the growing curves; at the end the launcher's
// last status says every process finished.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

// Last: <resolv.h>, which it includes, defines a macro `_res` that Eigen's headers use as a name.
#include <httplib.h>

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Json = nlohmann::json;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

TEST(LiveView, ALaunchServesItsProcessesTreeAndCurvesWhileItRuns) {
  const fs::path dir = fs::temp_directory_path() / ("cbtrl-live-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path log = dir.string() + ".log";
  // Long enough to be seen running in a few status files (about 3 s in Release);
  // the sanitizer build is slower, and a quarter of it lasts longer still (CI saw a tenth over in 5 s).
#if defined(__SANITIZE_ADDRESS__)
  const std::string budget = "--set stages[0].steps=8000 --set stages[1].steps=24000 ";
#else
  const std::string budget = "--set stages[0].steps=32000 --set stages[1].steps=96000 ";
#endif
  const std::string cmd =
      std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR + "/tests/data/cbtrl_short.yaml --actors 2 --domain 226 --serve 0 " +
      budget +
      "--set ppo.epochs=2 --set evaluation.episodes=2 "
      "--set evaluation.final_episodes=5 --set feasibility.pretrain_updates=200 --set feasibility.updates_per_collect=5 "
      "--out " +
      dir.string() + " > " + log.string() + " 2>&1";
  auto launch = std::async(std::launch::async, [&] {
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  });

  // The URL the launch prints: "cbtrl launch: live view of DIR at http://127.0.0.1:PORT/".
  int port = 0;
  for (auto end = std::chrono::steady_clock::now() + 60s; port == 0 && std::chrono::steady_clock::now() < end;) {
    const std::string text = slurp(log);
    const std::string marker = " at http://127.0.0.1:";
    const auto at = text.find("live view of ");
    const auto url = at == std::string::npos ? std::string::npos : text.find(marker, at);
    if (url != std::string::npos && text.find('/', url + marker.size()) != std::string::npos) {
      port = std::atoi(text.c_str() + url + marker.size());
    } else {
      std::this_thread::sleep_for(50ms);
    }
  }
  ASSERT_GT(port, 0) << slurp(log);
  httplib::Client c("127.0.0.1", port);

  // While it runs: every process reports, an actor acts on one of the tree's two action nodes in each of its 8 slots.
  bool saw_actor_acting = false, saw_learner = false, saw_rows = false, saw_tree = false;
  Json last;
  while (launch.wait_for(100ms) != std::future_status::ready && !(saw_actor_acting && saw_learner && saw_rows && saw_tree)) {
    if (auto res = c.Get("/api/processes"); res && res->status == 200) {
      last = Json::parse(res->body);
      for (const auto& p : last["processes"]) {
        if (!p.value("running", false) || !p.value("reported", false)) continue;
        if (p["role"] == "actor" && p["steps_per_second"].get<double>() > 0 && p["active_nodes"].size() == 8) {
          bool inside = true;
          for (const auto& n : p["active_nodes"]) inside = inside && n.get<int>() >= 1 && n.get<int>() <= 2;
          long steps = 0;
          for (const auto& n : p["node_steps"]) steps += n.get<long>();
          EXPECT_TRUE(inside) << p.dump();
          saw_actor_acting = saw_actor_acting || (inside && steps == p["env_steps"].get<long>() && p.contains("policy_lag"));
        }
        if (p["role"] == "learner" && p["controller_steps"].get<long>() > 0 && p["stage_steps"].get<long>() > 0)
          saw_learner = true;
      }
    }
    if (auto res = c.Get("/api/metrics"); res && res->status == 200)
      saw_rows = saw_rows || !Json::parse(res->body)["rows"].empty();
    if (!saw_tree) {
      if (auto res = c.Get("/api/tree"); res && res->status == 200) saw_tree = Json::parse(res->body)["nodes"].size() == 5;
    }
  }
  EXPECT_TRUE(saw_actor_acting) << last.dump();
  EXPECT_TRUE(saw_learner) << last.dump();
  EXPECT_TRUE(saw_rows);
  EXPECT_TRUE(saw_tree);
  ASSERT_EQ(launch.get(), 0) << slurp(log);

  // The launcher's last word: the four processes ended with exit code 0.
  const Json end = Json::parse(slurp(dir / "live" / "processes.json"));
  ASSERT_EQ(end["processes"].size(), 4u) << end.dump();
  for (const auto& p : end["processes"]) {
    EXPECT_FALSE(p["running"].get<bool>()) << p.dump();
    EXPECT_EQ(p.value("exit_code", -1), 0) << p.dump();
  }
  EXPECT_FALSE(c.Get("/api/run")) << "the view ends with the launch";
  fs::remove_all(dir);
  fs::remove(log);
}
