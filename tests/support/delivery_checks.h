#pragma once
// The exactly-once checks of a distributed run's delivery reports: every batch
// each actor published reached the learner and the feasibility trainer once, in
// order (sequence numbers 0..n-1), and the trainer's on-disk log holds each once.
// Include after <gtest/gtest.h>.

#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace cbtrl::testing {

/// `learner`, `trainer`: RUN/delivery/{learner,feasibility}.json; `actors`: each
/// actor's RUN/actors/<id>.json by id. Returns the batches the actors published.
inline long expectEveryBatchOnce(const nlohmann::json& learner, const nlohmann::json& trainer,
                                 const std::map<std::string, nlohmann::json>& actors) {
  EXPECT_TRUE(learner["complete"].get<bool>()) << learner.dump();
  EXPECT_TRUE(trainer["complete"].get<bool>()) << trainer.dump();
  EXPECT_EQ(learner["duplicates"].get<long>(), 0);
  EXPECT_EQ(trainer["duplicates"].get<long>(), 0);
  long published_total = 0;
  for (const auto& [actor, report] : actors) {
    const long published = report["batches_published"].get<long>();
    published_total += published;
    EXPECT_TRUE(report["acknowledged"].get<bool>()) << actor;
    for (const nlohmann::json* consumer : {&learner, &trainer}) {
      const auto& got = (*consumer)["actors"][actor];
      EXPECT_EQ(got["received"].get<long>(), published) << actor << " -> " << (*consumer)["consumer"];
      EXPECT_EQ(got["contiguous"].get<long>(), published) << actor << ": sequence numbers 0.." << published - 1;
      EXPECT_EQ(got["duplicates"].get<long>(), 0) << actor;
    }
  }
  EXPECT_EQ(trainer["log_records"].get<long>(), published_total) << "every batch is in the on-disk dataset once";
  return published_total;
}

}  // namespace cbtrl::testing
