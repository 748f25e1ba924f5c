// SPDX-License-Identifier: Apache-2.0
// Tests of fusion/clock_sync.h: offset and drift from one-way stamps, steps, fixed storage.
#include "fusion/clock_sync.h"

#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "common/alloc_counter.h"

namespace edgetrack {
namespace {

// An edge host whose CLOCK_MONOTONIC runs against the master's with an offset and a drift, and a
// network whose one-way delays are mostly short with a heavy tail of spikes.
class Link {
 public:
  explicit Link(uint64_t seed) : rng_(seed) {}

  int64_t hostStartUtime = 3'600'000'000;  // the host has been up an hour
  double offsetUs = 50'000;                // master - host at hostStartUtime
  double driftPpm = 40;
  int64_t realtimeMinusMonotonicUs = 1'766'000'000'000'000;
  double meanDelayUs = 1500;
  int64_t minDelayUs = 0;
  double spikeFraction = 0.2;  // delays of 5..40 ms: a congested network, not a step

  int64_t trueMaster(int64_t hostUtime) const {
    return hostUtime + std::llround(offsetUs + driftPpm * 1e-6 *
                                                   static_cast<double>(hostUtime - hostStartUtime));
  }

  ClockSample sample(int64_t hostUtime) {
    std::exponential_distribution<double> delay(1.0 / meanDelayUs);
    std::uniform_real_distribution<double> unit(0, 1);
    double d = static_cast<double>(minDelayUs) + delay(rng_);
    if (unit(rng_) < spikeFraction) d += 5000 + 35000 * unit(rng_);
    return {hostUtime, hostUtime + realtimeMinusMonotonicUs,
            trueMaster(hostUtime) + std::llround(d)};
  }

 private:
  std::mt19937_64 rng_;
};

constexpr int64_t kPeriodUs = 20'000;  // 50 Hz of messages

// Feeds `seconds` of samples from host time *t on, returns the largest error of toMasterUtime at
// the sample times from `checkAfterS` into the run on.
double feed(ClockSync& dut, Link& link, int64_t* t, double seconds, double checkAfterS = 1e9) {
  double worst = 0;
  const int64_t start = *t;
  for (; *t < start + static_cast<int64_t>(seconds * 1e6); *t += kPeriodUs) {
    dut.addSample(link.sample(*t));
    if (static_cast<double>(*t - start) >= checkAfterS * 1e6)
      worst = std::max(
          worst, static_cast<double>(std::llabs(dut.toMasterUtime(*t) - link.trueMaster(*t))));
  }
  return worst;
}

TEST(ClockSyncTest, OptionsAreValidated) {
  EXPECT_TRUE(ClockSyncOptions{}.validate().empty());
  ClockSyncOptions o;
  o.windowSamples = ClockSync::kMaxWindowSamples + 1;
  EXPECT_NE(o.validate().find("windowSamples"), std::string::npos);
  o = {};
  o.stepConfirmSamples = 0;
  EXPECT_NE(o.validate().find("stepConfirmSamples"), std::string::npos);
  o = {};
  o.minSamples = o.windowSamples + 1;
  EXPECT_NE(o.validate().find("minSamples"), std::string::npos);
}

TEST(ClockSyncTest, ValidOnlyAfterMinSamples) {
  ClockSyncOptions o;
  o.minSamples = 10;
  ClockSync dut(o);
  Link link(1);
  EXPECT_FALSE(dut.estimate().valid);
  int64_t t = link.hostStartUtime;
  for (int i = 0; i < 9; ++i, t += 100'000) dut.addSample(link.sample(t));
  EXPECT_FALSE(dut.estimate().valid);
  dut.addSample(link.sample(t));
  EXPECT_TRUE(dut.estimate().valid);
  dut.reset();
  EXPECT_FALSE(dut.estimate().valid);
  EXPECT_EQ(dut.windowCount(), 0);
}

TEST(ClockSyncTest, RecoversOffsetAndDriftUnderRandomDelays) {
  ClockSync dut;
  Link link(2);
  int64_t t = link.hostStartUtime;
  const double worst = feed(dut, link, &t, 90, 30);
  ::testing::Test::RecordProperty("worst_error_us", std::to_string(worst));
  ::testing::Test::RecordProperty("uncertainty_us", std::to_string(dut.estimate().uncertaintyUs));
  EXPECT_LT(worst, 200) << "microseconds";
  const ClockEstimate& e = dut.estimate();
  ASSERT_TRUE(e.valid);
  EXPECT_NEAR(e.driftPpm, link.driftPpm, 2);
  const double trueOffset = static_cast<double>(link.trueMaster(e.hostUtime) - e.hostUtime);
  EXPECT_NEAR(e.offsetUs, trueOffset, 200);
  // The uncertainty figure is small and covers the actual error.
  EXPECT_GT(e.uncertaintyUs, 0);
  EXPECT_LT(e.uncertaintyUs, 200);
  EXPECT_LE(std::abs(e.offsetUs - trueOffset), 3 * e.uncertaintyUs);
  EXPECT_EQ(dut.offsetStepCount(), 0);
  EXPECT_EQ(dut.realtimeStepCount(), 0);

  // The same samples averaged instead of enveloped are milliseconds off: the scenario tells a
  // lower-envelope estimator from a naive one.
  Link again(2);
  double sum = 0;
  int n = 0;
  for (int64_t h = again.hostStartUtime; h < t; h += kPeriodUs, ++n) {
    const ClockSample s = again.sample(h);
    sum += static_cast<double>(s.masterReceiveUtime - s.hostMonotonicUtime);
  }
  EXPECT_GT(std::abs(sum / n - trueOffset), 1000);
}

TEST(ClockSyncTest, KnownMinimumDelayIsSubtracted) {
  for (const int64_t assumed : {int64_t{0}, int64_t{400}}) {
    ClockSyncOptions o;
    o.assumedMinDelayUs = assumed;
    ClockSync dut(o);
    Link link(3);
    link.minDelayUs = 400;
    int64_t t = link.hostStartUtime;
    feed(dut, link, &t, 60);
    const double error = static_cast<double>(dut.toMasterUtime(t) - link.trueMaster(t));
    if (assumed == 0) {
      EXPECT_NEAR(error, 400, 100) << "the path's minimum delay stays in the offset";
    } else {
      EXPECT_LT(std::abs(error), 100);
    }
  }
}

TEST(ClockSyncTest, ForwardStepOfOneSecondIsDetectedAndReestimated) {
  ClockSync dut;
  Link link(4);
  int64_t t = link.hostStartUtime;
  EXPECT_LT(feed(dut, link, &t, 40, 30), 200);
  // The host suspended for a second: its monotonic clock missed it, the offset grew by 1 s.
  link.offsetUs += 1'000'000;
  int held = 0;
  int stepped = 0;
  for (int i = 0; i < 20; ++i, t += kPeriodUs) {
    const ClockSampleOutcome o = dut.addSample(link.sample(t));
    held += o == ClockSampleOutcome::kHeld;
    stepped += o == ClockSampleOutcome::kStepped;
  }
  EXPECT_EQ(stepped, 1);
  EXPECT_GE(held, 1);
  EXPECT_EQ(dut.offsetStepCount(), 1);
  EXPECT_LT(feed(dut, link, &t, 60, 30), 200);
  EXPECT_EQ(dut.offsetStepCount(), 1);
}

TEST(ClockSyncTest, BackwardStepOfOneSecondIsDetectedAtOnce) {
  ClockSync dut;
  Link link(5);
  int64_t t = link.hostStartUtime;
  feed(dut, link, &t, 40);
  link.offsetUs -= 1'000'000;
  EXPECT_EQ(dut.addSample(link.sample(t)), ClockSampleOutcome::kStepped);
  t += kPeriodUs;
  EXPECT_EQ(dut.offsetStepCount(), 1);
  EXPECT_EQ(dut.windowCount(), 1);
  EXPECT_LT(feed(dut, link, &t, 60, 30), 200);
  EXPECT_EQ(dut.offsetStepCount(), 1);
}

TEST(ClockSyncTest, LateFirstSamplesAreNotAStep) {
  ClockSync dut;
  Link link(10);
  int64_t t = link.hostStartUtime;
  for (int i = 0; i < 3; ++i, t += kPeriodUs) {
    ClockSample s = link.sample(t);
    s.masterReceiveUtime += 200'000;  // the link was still coming up
    dut.addSample(s);
  }
  EXPECT_LT(feed(dut, link, &t, 60, 30), 200);
  EXPECT_EQ(dut.offsetStepCount(), 0);
}

TEST(ClockSyncTest, ShortBurstOfLateMessagesIsNotAStep) {
  ClockSyncOptions o;
  o.stepConfirmSamples = 8;
  ClockSync dut(o);
  Link link(6);
  int64_t t = link.hostStartUtime;
  feed(dut, link, &t, 40);
  const double offsetBefore = dut.estimate().offsetUs;
  for (int i = 0; i < 7; ++i, t += kPeriodUs) {
    ClockSample s = link.sample(t);
    s.masterReceiveUtime += 300'000;  // stuck in a queue for 0.3 s
    EXPECT_EQ(dut.addSample(s), ClockSampleOutcome::kHeld);
  }
  EXPECT_EQ(dut.addSample(link.sample(t)), ClockSampleOutcome::kUsed);
  t += kPeriodUs;
  EXPECT_EQ(dut.offsetStepCount(), 0);
  EXPECT_EQ(dut.spikeCount(), 7);
  EXPECT_NEAR(dut.estimate().offsetUs, offsetBefore, 200);
}

TEST(ClockSyncTest, RealtimeStepIsCountedAndLeavesTheMonotonicEstimate) {
  ClockSync dut;
  Link link(7);
  int64_t t = link.hostStartUtime;
  feed(dut, link, &t, 40);
  EXPECT_EQ(dut.realtimeStepCount(), 0);
  link.realtimeMinusMonotonicUs += 1'000'000;  // NTP set the host's wall clock
  EXPECT_EQ(dut.addSample(link.sample(t)), ClockSampleOutcome::kUsed);
  t += kPeriodUs;
  EXPECT_EQ(dut.realtimeStepCount(), 1);
  EXPECT_EQ(dut.hostRealtimeMinusMonotonicUs(), link.realtimeMinusMonotonicUs);
  EXPECT_LT(feed(dut, link, &t, 10, 0), 200);
  EXPECT_EQ(dut.realtimeStepCount(), 1);
  EXPECT_EQ(dut.offsetStepCount(), 0);
}

TEST(ClockSyncTest, UncertaintyGrowsAwayFromTheWindow) {
  ClockSync dut;
  Link link(8);
  int64_t t = link.hostStartUtime;
  feed(dut, link, &t, 60);
  EXPECT_GT(dut.uncertaintyUsAt(t + 600'000'000), 2 * dut.uncertaintyUsAt(t));
}

TEST(ClockSyncTest, NoAllocationAfterConstruction) {
  ClockSync dut;
  Link link(9);
  std::vector<ClockSample> samples;
  for (int64_t h = link.hostStartUtime; h < link.hostStartUtime + 120'000'000; h += kPeriodUs)
    samples.push_back(link.sample(h));
  samples[3000].masterReceiveUtime -= 2'000'000;  // a step on the way
  AllocationCounter::start();
  int64_t sum = 0;
  for (const ClockSample& s : samples) {
    dut.addSample(s);
    sum += dut.toMasterUtime(s.hostMonotonicUtime);
  }
  EXPECT_EQ(AllocationCounter::stop(), 0);
  EXPECT_EQ(dut.offsetStepCount(), 2);  // down at the bad sample, back up on the next ones
  EXPECT_NE(sum, 0);
}

}  // namespace
}  // namespace edgetrack
