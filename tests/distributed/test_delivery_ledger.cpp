// The exactly-once bookkeeping of the learner and the feasibility trainer.
#include <gtest/gtest.h>

#include "cbtrl/distributed/delivery_ledger.h"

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
