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
#include <regex>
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
  const std::string cmd = std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short.yaml --actors 2 --domain 217 --serve 0 --set evaluation.final_episodes=10 "
                          "--out " + dir.string() + " > " + log.string() + " 2>&1";
  auto launch = std::async(std::launch::async, [&] {
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  });

  // The URL the launch prints.
  const std::regex url("live view of .* at http://127\\.0\\.0\\.1:(\\d+)/");
  int port = 0;
  for (auto end = std::chrono::steady_clock::now() + 60s; port == 0 && std::chrono::steady_clock::now() < end;) {
    std::smatch m;
    const std::string text = slurp(log);
    if (std::regex_search(text, m, url)) port = std::stoi(m[1]);
    else std::this_thread::sleep_for(50ms);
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
        if (p["role"] == "learner" && p["policy_version"].get<long>() >= 1) saw_learner = true;
      }
    }
    if (auto res = c.Get("/api/metrics"); res && res->status == 200) saw_rows = saw_rows || !Json::parse(res->body)["rows"].empty();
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
