// DDS Security (docs/security.md): with the files of scripts/make-certs.sh a run
// finishes, a participant without the run's credentials matches nothing of it,
// and a role cannot write a topic its permissions do not grant.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "cbtrl/distributed/process.h"
#include "cbtrl/transport/transport.h"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using namespace cbtrl;

namespace {

// One CA and set of credentials for every test of this binary.
const fs::path& credentials() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("cbtrl-security-" + std::to_string(::getpid()));
    fs::remove_all(d);
    const std::string cmd = "bash " + std::string(CBTRL_SOURCE_DIR) + "/scripts/make-certs.sh " + d.string() + " 30 > /dev/null";
    if (std::system(cmd.c_str()) != 0) throw std::runtime_error("make-certs.sh failed");
    return d;
  }();
  return dir;
}

// The credentials go when the tests are done.
struct RemoveCredentials : ::testing::Environment {
  void TearDown() override { fs::remove_all(fs::temp_directory_path() / ("cbtrl-security-" + std::to_string(::getpid()))); }
};
const auto* const remove_credentials = ::testing::AddGlobalTestEnvironment(new RemoveCredentials);

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

transport::TransportOptions options(int domain, const std::string& partition, const std::string& role) {
  transport::TransportOptions t;
  t.domain_id = domain;
  t.name = "test/" + (role.empty() ? std::string("stranger") : role);
  t.partition = partition;
  if (!role.empty()) {
    t.security_dir = credentials().string();
    t.security_role = role;
  }
  return t;
}

}  // namespace

TEST(Security, ARoleCannotWriteATopicItsPermissionsDoNotGrant) {
  const int domain = 30 + ::getpid() % 150;
  transport::Participant actor(options(domain, "cbtrl-run:perm", "actor"));
  EXPECT_NO_THROW(transport::TransitionPublisher(actor, "actor-0"));
  EXPECT_NO_THROW(transport::StatsPublisher{actor});
  EXPECT_THROW(transport::ControlPublisher{actor}, transport::TransportError) << "only the learner writes control";
  EXPECT_THROW(transport::WeightsPublisher{actor}, transport::TransportError) << "only the learner and the trainer write weights";
  transport::Participant launcher(options(domain, "cbtrl-run:perm", "launcher"));
  EXPECT_THROW(transport::StatsPublisher{launcher}, transport::TransportError) << "the launcher only reads";
  EXPECT_NO_THROW(transport::ControlSubscriber{launcher});
}

TEST(Security, AMissingFileIsNamed) {
  transport::TransportOptions t = options(31, "cbtrl-run:missing", "actor");
  t.security_role = "pilot";  // no such role's files
  try {
    transport::Participant p(t);
    FAIL() << "a participant without its files";
  } catch (const transport::TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("pilot_cert.pem is missing"), std::string::npos) << e.what();
  }
}

TEST(Security, ASecuredRunFinishesAndAStrangerWithoutCredentialsMatchesNothingOfIt) {
  const fs::path dir = fs::temp_directory_path() / ("cbtrl-secured-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const int domain = 225;  // its own: with ctest -j a shared domain mixes runs and their shared-memory checks
  const fs::path log = dir.string() + ".log";
  const std::string cmd = std::string(CBTRL_CLI) + " launch " + CBTRL_SOURCE_DIR +
                          "/tests/data/cbtrl_short.yaml --actors 2 --domain " + std::to_string(domain) + " --security " +
                          credentials().string() +
                          " --set feasibility.pretrain_updates=50 --set feasibility.updates_per_collect=5"
                          " --set stages[0].steps=4096 --set stages[1].steps=4096 --out " +
                          dir.string() + " > " + log.string() + " 2>&1";
  int code = -1;
  std::atomic<bool> ended = false;
  std::thread launcher([&] {
    code = std::system(cmd.c_str());
    ended = true;
  });
  // A stranger in the run's partition, without credentials: it must not match the
  // run's readers or writers, so it can neither send nor hear anything.
  transport::Participant stranger(options(domain, distributed::runPartition(dir.lexically_normal().string()), ""));
  transport::TransitionPublisher forged(stranger, "actor-0");
  transport::ControlSubscriber control(stranger);
  transport::StatsSubscriber stats(stranger);
  int matched = 0;
  long heard = 0;
  while (!ended) {  // for the whole run
    matched = std::max(matched, forged.matchedReaders());
    heard += static_cast<long>(control.take(50ms).size() + stats.take(0ms).size());
  }
  launcher.join();
  ASSERT_EQ(code, 0) << slurp(log);
  EXPECT_EQ(matched, 0) << "an unauthenticated participant matched a reader of the secured run";
  EXPECT_EQ(heard, 0) << "an unauthenticated participant received the run's control or statistics";
  const auto learner = nlohmann::json::parse(slurp(dir / "delivery" / "learner.json"));
  EXPECT_TRUE(learner["complete"].get<bool>()) << learner.dump();
  EXPECT_EQ(learner["rejected_batches"].get<long>(), 0);
  EXPECT_TRUE(fs::exists(dir / "eval.json"));
  fs::remove_all(dir);
  fs::remove(log);
}
