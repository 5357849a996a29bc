// The background worker runs jobs in submission order on one thread, wait()
// returns once all have run, and a job's exception reaches wait().
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "cbtrl/training/background_worker.h"

using cbtrl::training::BackgroundWorker;

TEST(BackgroundWorker, RunsJobsInOrderOnItsOwnThreadAndWaitReturnsWhenAllHaveRun) {
  BackgroundWorker worker(2);  // a small queue: submit blocks while it is full
  std::vector<int> order;      // written by the worker only
  std::atomic<bool> elsewhere{true};
  const auto caller = std::this_thread::get_id();
  for (int i = 0; i < 50; ++i) {
    worker.submit([&, i] {
      if (std::this_thread::get_id() == caller) elsewhere = false;
      if (i % 10 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      order.push_back(i);
    });
  }
  worker.wait();
  ASSERT_EQ(order.size(), 50u);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(order[i], i);
  EXPECT_TRUE(elsewhere);
}

TEST(BackgroundWorker, AJobsExceptionReachesWaitAndTheJobsAfterItAreSkipped) {
  BackgroundWorker worker;
  int ran = 0;
  worker.submit([&] { ++ran; });
  worker.submit([] { throw std::runtime_error("estimator diverged"); });
  worker.submit([&] { ++ran; });
  try {
    worker.wait();
    FAIL() << "wait() must rethrow";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "estimator diverged");
  }
  EXPECT_EQ(ran, 1);
  worker.submit([&] { ++ran; });  // usable again afterwards
  worker.wait();
  EXPECT_EQ(ran, 2);
}
