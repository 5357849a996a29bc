// Processes on separate "hosts": network namespaces joined by veth pairs to a
// bridge, each with its own /dev/shm (a mount namespace), so that only UDP through
// a Fast DDS Discovery Server can carry the run. The learner, the feasibility
// trainer and the server share one host; each actor has its own. Every batch
// arrives exactly once, also across an actor's link cut for a few seconds.
// Needs root (ip netns); skipped with a message otherwise.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "../support/delivery_checks.h"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Json = nlohmann::json;

namespace {

int sh(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

Json readJson(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error("missing " + p.string());
  return Json::parse(in);
}

// Four namespaces of this test's own: a hub with a bridge, and hosts a, b, c on
// 10.231.9.0/24 (no route out: the traffic stays on links the test made).
struct Hosts {
  std::string prefix = "cbt" + std::to_string(::getpid() % 100000);
  bool made = false;
  std::string ns(char host) const { return prefix + host; }
  std::string ip(char host) const { return "10.231.9." + std::to_string(host - 'a' + 1); }

  bool make() {
    if (sh("ip netns add " + ns('h') + " 2>/dev/null") != 0) return false;
    made = true;
    bool ok = sh("ip -n " + ns('h') + " link add br0 type bridge && ip -n " + ns('h') + " link set br0 up && ip -n " + ns('h') +
                 " link set lo up") == 0;
    for (const char h : {'a', 'b', 'c'}) {
      ok = ok && sh("ip netns add " + ns(h)) == 0 &&
           sh("ip -n " + ns(h) + " link add v0 type veth peer name p" + h + " netns " + ns('h')) == 0 &&
           sh("ip -n " + ns('h') + " link set p" + std::string(1, h) + " master br0 up") == 0 &&
           sh("ip -n " + ns(h) + " addr add " + ip(h) + "/24 dev v0 && ip -n " + ns(h) + " link set v0 up && ip -n " + ns(h) +
              " link set lo up") == 0;
    }
    return ok;
  }
  // A command on host `h`, with a /dev/shm of its own: shared memory cannot reach another host.
  std::string on(char h, const std::string& command) const {
    return "ip netns exec " + ns(h) + " unshare --mount sh -c 'mount -t tmpfs tmpfs /dev/shm && exec " + command + "'";
  }
  ~Hosts() {
    if (!made) return;
    for (const char h : {'a', 'b', 'c', 'h'}) {
      sh("ip netns pids " + ns(h) + " 2>/dev/null | xargs -r kill -9 2>/dev/null");
      sh("ip netns del " + ns(h) + " 2>/dev/null");
    }
  }
};

}  // namespace

TEST(MultiHost, ActorsOnOtherHostsReachTheLearnerThroughADiscoveryServerAndACutLinkLosesNothing) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root for ip netns (the CI machine runs as root)";
  Hosts hosts;
  if (!hosts.make()) GTEST_SKIP() << "ip netns is not available here";
  const fs::path dir = fs::temp_directory_path() / ("cbtrl-multihost-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "a");
  const std::string bin = fs::path(CBTRL_CLI).parent_path().string();
  const std::string server = hosts.ip('a') + ":11811";
  // Learning is not what this test checks (2 PPO epochs, few estimator updates and evaluation episodes), but the
  // Goal stage is long enough (about 4 s in Release) for a 3 s cut inside it.
  const std::string common =
      " --config " + std::string(CBTRL_SOURCE_DIR) +
      "/tests/data/cbtrl_short.yaml --run-id multihost --domain 7"
      " --network udp --discovery-server " +
      server +
      " --discovery-timeout 20 --set stages[0].steps=8000 --set stages[1].steps=32000 --set ppo.epochs=2"
      " --set evaluation.episodes=2 --set evaluation.final_episodes=5 --set feasibility.pretrain_updates=200"
      " --set feasibility.updates_per_collect=5";
  std::vector<std::future<int>> roles;
  auto start = [&](char host, const std::string& command, const std::string& log) {
    const std::string line = hosts.on(host, command) + " > " + (dir / (log + ".log")).string() + " 2>&1";
    roles.push_back(std::async(std::launch::async, [line] { return sh(line); }));
  };
  auto server_run = std::async(std::launch::async, [&] {
    return sh(hosts.on('a', "fast-discovery-server -i 0 -l " + hosts.ip('a') + " -p 11811") + " > " +
              (dir / "server.log").string() + " 2>&1");
  });
  start('a',
        bin + "/cbtrl-learner" + common + " --run-dir " + (dir / "a").string() + " --actors 2 --interface " + hosts.ip('a') +
            " --stall-timeout 60",
        "learner");
  start('a',
        bin + "/cbtrl-feasibility" + common + " --run-dir " + (dir / "a").string() + " --actors 2 --interface " + hosts.ip('a'),
        "feasibility");
  for (const char h : {'b', 'c'}) {
    const int index = h - 'b';
    start(h,
          bin + "/cbtrl-actor" + common + " --run-dir " + (dir / std::string(1, h)).string() + " --id actor-" +
              std::to_string(index) + " --index " + std::to_string(index) + " --actors 2 --interface " + hosts.ip(h),
          "actor-" + std::to_string(index));
  }

  // Cut actor-0's host off once the Goal stage runs, for 3 s.
  bool cut = false;
  for (auto end = std::chrono::steady_clock::now() + 120s; std::chrono::steady_clock::now() < end;) {
    if (slurp(dir / "learner.log").find("stage 1 (Goal") != std::string::npos) {
      std::this_thread::sleep_for(1s);
      ASSERT_EQ(sh("ip -n " + hosts.ns('b') + " link set v0 down"), 0);
      std::this_thread::sleep_for(3s);
      ASSERT_EQ(sh("ip -n " + hosts.ns('b') + " link set v0 up"), 0);
      cut = true;
      break;
    }
    if (roles[0].wait_for(50ms) == std::future_status::ready) break;
  }
  const char* names[] = {"learner", "feasibility", "actor-0", "actor-1"};
  for (std::size_t i = 0; i < roles.size(); ++i) {
    ASSERT_EQ(roles[i].wait_for(180s), std::future_status::ready) << names[i] << " did not end";
    EXPECT_EQ(roles[i].get(), 0) << names[i] << ":\n" << slurp(dir / (std::string(names[i]) + ".log"));
  }
  sh("ip netns pids " + hosts.ns('a') + " | xargs -r kill");  // the Discovery Server
  server_run.wait();
  EXPECT_TRUE(cut) << "the learner never reached its Goal stage:\n" << slurp(dir / "learner.log");
  EXPECT_NE(slurp(dir / "server.log").find("Server is running"), std::string::npos) << slurp(dir / "server.log");

  // Every batch each actor published reached the learner and the trainer once, in order, and is on the trainer's disk once.
  std::map<std::string, Json> actors;
  for (const char h : {'b', 'c'}) {
    const std::string actor = "actor-" + std::to_string(h - 'b');
    actors[actor] = readJson(dir / std::string(1, h) / "actors" / (actor + ".json"));
    EXPECT_GT(actors[actor]["batches_published"].get<long>(), 20) << actor;
  }
  cbtrl::testing::expectEveryBatchOnce(readJson(dir / "a" / "delivery" / "learner.json"),
                                       readJson(dir / "a" / "delivery" / "feasibility.json"), actors);
  EXPECT_TRUE(fs::exists(dir / "a" / "eval.json")) << "the learner's run directory is complete";
  fs::remove_all(dir);
}

TEST(MultiHost, AnUnreachableDiscoveryServerIsAnErrorNamingItsAddressAfterABoundedWait) {
  const std::string bin = fs::path(CBTRL_CLI).parent_path().string();
  const fs::path dir = fs::temp_directory_path() / ("cbtrl-noserver-" + std::to_string(::getpid()));
  const fs::path log = dir.string() + ".log";
  // 127.0.0.1:9 (discard): nothing answers there.
  const auto started = std::chrono::steady_clock::now();
  const int code = sh(
      bin + "/cbtrl-actor --config " + std::string(CBTRL_SOURCE_DIR) + "/tests/data/cbtrl_short.yaml --run-dir " + dir.string() +
      " --network udp --interface 127.0.0.1 --discovery-server 127.0.0.1:9 --discovery-timeout 2 > " + log.string() + " 2>&1");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_EQ(code, 1);
  EXPECT_NE(slurp(log).find("no Fast DDS Discovery Server answered at 127.0.0.1:9 within 2 s"), std::string::npos) << slurp(log);
  EXPECT_LT(seconds, 30);
  // A list that does not parse is named before anything starts.
  for (const std::string bad : {"10.0.0.1:70000", "no-such-host.invalid:11811", "a b:1", ";"}) {
    EXPECT_EQ(sh(bin + "/cbtrl-actor --config " + std::string(CBTRL_SOURCE_DIR) + "/tests/data/cbtrl_short.yaml --run-dir " +
                 dir.string() + " --discovery-server '" + bad + "' > " + log.string() + " 2>&1"),
              2)
        << bad;
    EXPECT_NE(slurp(log).find("discovery server"), std::string::npos) << bad << ": " << slurp(log);
  }
  EXPECT_EQ(sh(bin + "/cbtrl-actor --config " + std::string(CBTRL_SOURCE_DIR) + "/tests/data/cbtrl_short.yaml --run-dir " +
               dir.string() + " --network tcp > " + log.string() + " 2>&1"),
            2);
  EXPECT_NE(slurp(log).find("network 'tcp'"), std::string::npos) << slurp(log);
  fs::remove_all(dir);
  fs::remove(log);
}
