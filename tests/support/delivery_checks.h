#pragma once
// The exactly-once checks of a distributed run's delivery reports: every batch
// each actor published reached the learner and the feasibility trainer once, in
// order (sequence numbers 0..n-1), and the trainer's on-disk log holds each once.
// Include after <gtest/gtest.h>.

#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace cbtrl::testing {

/// Every batch of each actor reached this consumer once, in order; `report`:
/// RUN/delivery/<consumer>.json, `actors`: each actor's RUN/actors/<id>.json by id.
/// Returns the batches the actors published.
inline long expectEveryBatchOnceAt(const nlohmann::json& report, const std::map<std::string, nlohmann::json>& actors) {
  EXPECT_TRUE(report["complete"].get<bool>()) << report.dump();
  EXPECT_EQ(report["duplicates"].get<long>(), 0) << report["consumer"];
  long published_total = 0;
  for (const auto& [actor, own] : actors) {
    const long published = own["batches_published"].get<long>();
    published_total += published;
    EXPECT_TRUE(own["acknowledged"].get<bool>()) << actor;
    const auto& got = report["actors"][actor];
    EXPECT_EQ(got["received"].get<long>(), published) << actor << " -> " << report["consumer"];
    EXPECT_EQ(got["contiguous"].get<long>(), published) << actor << ": sequence numbers 0.." << published - 1;
    EXPECT_EQ(got["duplicates"].get<long>(), 0) << actor;
  }
  return published_total;
}

/// The feasibility trainer got every batch once and its on-disk log holds each once.
inline long expectEveryBatchLoggedOnce(const nlohmann::json& trainer, const std::map<std::string, nlohmann::json>& actors) {
  const long published_total = expectEveryBatchOnceAt(trainer, actors);
  EXPECT_EQ(trainer["log_records"].get<long>(), published_total) << "every batch is in the on-disk dataset once";
  return published_total;
}

/// `learner`, `trainer`: RUN/delivery/{learner,feasibility}.json: both got every batch once.
inline long expectEveryBatchOnce(const nlohmann::json& learner, const nlohmann::json& trainer,
                                 const std::map<std::string, nlohmann::json>& actors) {
  expectEveryBatchOnceAt(learner, actors);
  return expectEveryBatchLoggedOnce(trainer, actors);
}

}  // namespace cbtrl::testing
