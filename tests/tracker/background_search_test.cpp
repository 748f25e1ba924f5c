// SPDX-License-Identifier: Apache-2.0
// Tests of tracker/background_search.h: the CPU token bucket and the worker on a frame copy.
#include "tracker/background_search.h"

#include <algorithm>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

TEST(CpuBudgetTest, UnlimitedAlwaysAllows) {
  CpuBudget dut;
  EXPECT_FALSE(dut.limited());
  dut.charge(0, 1000000000);
  EXPECT_TRUE(dut.allows(0));
}

TEST(CpuBudgetTest, StartsFullAndRefusesUntilTheDebtIsEarnedBack) {
  CpuBudget dut(0.25);
  EXPECT_TRUE(dut.allows(0));
  // A search of 100 ms CPU: the bucket (62.5 ms) goes 37.5 ms into debt.
  dut.charge(0, 100000);
  EXPECT_FALSE(dut.allows(0));
  EXPECT_FALSE(dut.allows(149000));  // 37.25 ms earned of the 37.5 owed
  // Dearer than the whole bucket: the next one waits for a full bucket (another 250 ms).
  EXPECT_FALSE(dut.allows(151000 + 240000));
  EXPECT_TRUE(dut.allows(151000 + 250000));
}

TEST(CpuBudgetTest, AllowsWhileTheBucketHoldsWhatTheLastSearchCost) {
  CpuBudget dut(0.5);  // holds 125 ms
  EXPECT_TRUE(dut.allows(0));
  dut.charge(0, 40000);
  EXPECT_TRUE(dut.allows(0));  // 85 left >= 40
  dut.charge(0, 40000);
  EXPECT_TRUE(dut.allows(0));  // 45 left
  dut.charge(0, 40000);
  EXPECT_FALSE(dut.allows(0));     // 5 left < 40
  EXPECT_TRUE(dut.allows(70000));  // + 35 earned
}

// Searches asked for without pause (a blank wall) use the share over time, and within any window
// of one second at most share x (1 s + the bucket's window) plus one search.
TEST(CpuBudgetTest, SearchesWithoutPauseUseTheShare) {
  for (const int64_t costUs : {2000, 30000, 470000}) {
    CpuBudget dut(0.25);
    std::vector<std::pair<int64_t, int64_t>> runs;  // start, cost
    int64_t now = 0;
    const int64_t frameUs = 33333;
    const int64_t endUs = 60000000;
    while (now < endUs) {
      if (dut.allows(now)) {
        runs.emplace_back(now, costUs);
        now += costUs;  // a single worker: the next frame that can start one is after it
        dut.charge(now, costUs);
      }
      now += frameUs;
    }
    int64_t total = 0;
    for (const auto& r : runs) total += r.second;
    const double share = static_cast<double>(total) / static_cast<double>(endUs);
    EXPECT_LE(share, 0.25 + static_cast<double>(CpuBudget::kCapacityWindowUs) * 0.25 / endUs +
                         static_cast<double>(costUs) / endUs)
        << costUs;
    // ... and does not waste it: cheap searches are limited by one a frame, dear ones lose what
    // the full bucket cannot hold while they run (share / (1 + share) of a core).
    const double cost = static_cast<double>(costUs);
    EXPECT_GT(share, 0.9 * std::min(0.25 / 1.25, cost / (cost + frameUs))) << costUs;
    for (int64_t w = 0; w + 1000000 <= endUs; w += 100000) {
      int64_t inWindow = 0;
      for (const auto& r : runs) {
        if (r.first >= w && r.first < w + 1000000) inWindow += r.second;
      }
      EXPECT_LE(inWindow, 250000 + 62500 + costUs) << costUs << " window at " << w;
    }
  }
}

// Records which thread it ran on and what it saw of its copy.
struct ProbeJob {
  std::thread::id ranOn;
  int firstPixel = -1;
  int runs = 0;
  void run(const cv::Mat& image) {
    ranOn = std::this_thread::get_id();
    firstPixel = image.at<uint8_t>(0, 0);
    ++runs;
  }
};

TEST(BackgroundSearchTest, RunsOnACopyOnItsOwnThreadAndHandsTheResultBackOnce) {
  BackgroundSearch<ProbeJob> dut;
  cv::Mat frame(4, 6, CV_8UC1, cv::Scalar(17));
  EXPECT_TRUE(dut.idle());
  dut.hold(true);
  ASSERT_TRUE(dut.start(frame, 42));
  EXPECT_FALSE(dut.start(frame, 43));  // one at a time
  frame.setTo(99);                     // the frame goes back to the camera: the copy is kept
  EXPECT_TRUE(dut.busy());
  EXPECT_FALSE(dut.collect([](const ProbeJob&, const auto&) {}));
  dut.hold(false);
  dut.wait();
  bool collected = false;
  EXPECT_TRUE(dut.collect([&](const ProbeJob& job, const auto& outcome) {
    collected = true;
    EXPECT_NE(job.ranOn, std::this_thread::get_id());
    EXPECT_EQ(job.firstPixel, 17);
    EXPECT_EQ(job.runs, 1);
    EXPECT_EQ(outcome.frameSeq, 42u);
    EXPECT_GE(outcome.cpuUs, 0);
  }));
  EXPECT_TRUE(collected);
  EXPECT_FALSE(dut.collect([](const ProbeJob&, const auto&) {}));
  EXPECT_TRUE(dut.idle());
}

TEST(BackgroundSearchTest, DestroyedWhileHeldOrQueuedLeavesNothingBehind) {
  auto dut = std::make_unique<BackgroundSearch<ProbeJob>>();
  dut->hold(true);
  ASSERT_TRUE(dut->start(cv::Mat(2, 2, CV_8UC1, cv::Scalar(1)), 1));
  dut.reset();  // must return: the held job is dropped, the thread joined
  SUCCEED();
}

}  // namespace
}  // namespace edgetrack
