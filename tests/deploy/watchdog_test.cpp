// SPDX-License-Identifier: Apache-2.0
// Tests of ProgressWatchdog: pings only on progress, at most once per quarter interval.
#include "apps/edgetrackd/watchdog.h"

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

TEST(ProgressWatchdogTest, DisabledWithoutInterval) {
  ProgressWatchdog dut_(0);
  EXPECT_FALSE(dut_.enabled());
  EXPECT_FALSE(dut_.onProgress(0));
  EXPECT_FALSE(dut_.onProgress(1000000000));
}

TEST(ProgressWatchdogTest, FirstProgressPingsAtOnce) {
  ProgressWatchdog dut_(2000000);
  EXPECT_TRUE(dut_.enabled());
  EXPECT_EQ(dut_.pingPeriodUsec(), 500000u);
  EXPECT_TRUE(dut_.onProgress(123));
}

TEST(ProgressWatchdogTest, RateLimitedToAQuarterInterval) {
  ProgressWatchdog dut_(2000000);
  ASSERT_TRUE(dut_.onProgress(1000));
  EXPECT_FALSE(dut_.onProgress(1000 + 499999));
  EXPECT_TRUE(dut_.onProgress(1000 + 500000));
  EXPECT_FALSE(dut_.onProgress(1000 + 500001));
}

TEST(ProgressWatchdogTest, PingsFollowFrequentProgressAtMostAQuarterPlusOneStepApart) {
  ProgressWatchdog dut_(1000000);
  const int64_t stepUs = 33333;  // 30 fps
  int64_t last = -1, maxGap = 0;
  for (int64_t t = 0; t < 10000000; t += stepUs) {
    if (dut_.onProgress(t)) {
      if (last >= 0) maxGap = std::max(maxGap, t - last);
      last = t;
    }
  }
  EXPECT_GE(maxGap, 250000);
  EXPECT_LE(maxGap, 250000 + stepUs);
}

TEST(ProgressWatchdogTest, NoProgressNoPing) {
  // Nothing calls onProgress while the loop is stuck, so the only question is what happens when
  // it comes back: one ping, not a burst to catch up.
  ProgressWatchdog dut_(1000000);
  ASSERT_TRUE(dut_.onProgress(0));
  EXPECT_TRUE(dut_.onProgress(60000000));
  EXPECT_FALSE(dut_.onProgress(60000001));
}

TEST(ProgressWatchdogTest, TinyIntervalStillEnabled) {
  ProgressWatchdog dut_(3);
  EXPECT_TRUE(dut_.enabled());
  EXPECT_TRUE(dut_.onProgress(0));
  EXPECT_TRUE(dut_.onProgress(1));
}

}  // namespace
}  // namespace edgetrack
