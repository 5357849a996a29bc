// The exactly-once bookkeeping of the learner and the feasibility trainer, and the
// trainer's restart state.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "cbtrl/distributed/delivery_ledger.h"
#include "cbtrl/distributed/trainer_restart_state.h"

using cbtrl::distributed::DeliveryLedger;

TEST(DeliveryLedger, OutOfOrderArrivalsCompleteAndDuplicatesAreRefusedAndCounted) {
  DeliveryLedger ledger;
  EXPECT_TRUE(ledger.record("a", 1));
  EXPECT_FALSE(ledger.complete("a", 2)) << "batch 0 is missing";
  EXPECT_TRUE(ledger.record("a", 0));
  EXPECT_TRUE(ledger.complete("a", 2));
  EXPECT_FALSE(ledger.record("a", 1)) << "already counted in the contiguous prefix";
  EXPECT_TRUE(ledger.record("a", 5));
  EXPECT_FALSE(ledger.record("a", 5)) << "already counted beyond a gap";
  EXPECT_EQ(ledger.duplicates(), 2u);
  EXPECT_EQ(ledger.received("a"), 3u);
  EXPECT_FALSE(ledger.complete("a", 6));
  EXPECT_TRUE(ledger.complete("b", 0)) << "an actor that published nothing is complete";
  EXPECT_FALSE(ledger.complete("b", 1));
  ledger.noteVersions("a", 7, 3);
  ledger.noteVersions("a", 4, 9);
  const auto j = ledger.toJson();
  EXPECT_EQ(j["a"]["first_missing"], 2);
  EXPECT_EQ(j["a"]["duplicates"], 2);
  EXPECT_EQ(j["a"]["max_policy_version_used"], 7);
  EXPECT_EQ(j["a"]["max_estimator_version_used"], 9);
}

TEST(DeliveryLedger, AConsumerJoiningLateBeginsEachActorsRecordAtItsFirstArrival) {
  // A restarted learner gets each actor's batches from the oldest its writer kept.
  DeliveryLedger ledger = DeliveryLedger::joiningLate();
  EXPECT_TRUE(ledger.record("a", 40));
  EXPECT_TRUE(ledger.record("a", 41));
  EXPECT_TRUE(ledger.complete("a", 42)) << "0..39 were its predecessor's";
  EXPECT_EQ(ledger.received("a"), 2u);
  EXPECT_FALSE(ledger.record("a", 12)) << "before its record began: a duplicate of its predecessor's";
  EXPECT_TRUE(ledger.record("a", 43));
  EXPECT_FALSE(ledger.complete("a", 45)) << "44 is missing";
  EXPECT_TRUE(ledger.record("b", 0));
  EXPECT_EQ(ledger.contiguous().at("a"), 42u);
  EXPECT_EQ(ledger.contiguous().at("b"), 1u);
  const auto j = ledger.toJson();
  EXPECT_EQ(j["a"]["joined_at"], 40);
  EXPECT_EQ(j["a"]["received"], 3);
  EXPECT_EQ(j["a"]["first_missing"], 42);
  // A consumer from the start never says where it joined.
  DeliveryLedger from_start;
  from_start.record("a", 0);
  EXPECT_FALSE(from_start.toJson()["a"].contains("joined_at"));
}

TEST(TrainerRestartState, AStateWrittenBeforeTheFirstPublicationReadsBackAndAMalformedOneIsNamed) {
  // A trainer killed in stage 0, before it had published an estimator, wrote
  // state.json without "versions", and every restart then died reading it
  // (found by scripts/chaos-launch.sh).
  namespace fs = std::filesystem;
  const fs::path path = fs::temp_directory_path() / ("cbtrl_trainer_state_" + std::to_string(::getpid()) + ".json");
  cbtrl::distributed::RestartState st;
  st.checkpoint_stage = 0;
  cbtrl::distributed::writeRestartState(path, st);
  const auto back = cbtrl::distributed::readRestartState(path);
  EXPECT_EQ(back.stage, -1);
  EXPECT_TRUE(back.versions.empty());
  EXPECT_EQ(back.checkpoint_stage, 0);
  st.stage = 1;
  st.versions = {{2, 41}};
  st.held = {2};
  cbtrl::distributed::writeRestartState(path, st);
  EXPECT_EQ(cbtrl::distributed::readRestartState(path).versions.at(2), 41u);
  EXPECT_EQ(cbtrl::distributed::readRestartState(path).held, std::set<int>{2});
  { std::ofstream(path) << R"({"stage": 1})"; }
  try {
    cbtrl::distributed::readRestartState(path);
    ADD_FAILURE() << "a malformed state was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string() + ": not a feasibility trainer's restart state"), std::string::npos)
        << e.what();
  }
  fs::remove(path);
  EXPECT_EQ(cbtrl::distributed::readRestartState(path).stage, -1) << "no file: a first start";
}
