// SPDX-License-Identifier: Apache-2.0
// Tests of LatencyStats (against a sorted reference) and RateMeter.
#include "transport/latency_stats.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>
#include <vector>

namespace edgetrack {
namespace {

class LatencyStatsTest : public ::testing::Test {
 protected:
  // Heap: the histogram is ~9 KiB, kept off the test's stack like in the daemon.
  std::unique_ptr<LatencyStats> owner_ = std::make_unique<LatencyStats>();
  LatencyStats& dut_ = *owner_;
};

// Nearest-rank percentile of the sorted samples, the definition LatencyStats documents.
int64_t referencePercentile(const std::vector<int64_t>& sorted, double p) {
  const double exactRank = p * static_cast<double>(sorted.size()) / 100.0;
  std::size_t rank = static_cast<std::size_t>(std::ceil(exactRank - 1e-9));
  rank = std::clamp<std::size_t>(rank, 1, sorted.size());
  return sorted[rank - 1];
}

void expectWithinResolution(int64_t actual, int64_t expected, double p) {
  const double tolerance = std::max(0.0, expected * LatencyStats::kRelativeResolution);
  EXPECT_LE(std::abs(static_cast<double>(actual - expected)), tolerance)
      << "p" << p << ": got " << actual << ", exact " << expected;
}

TEST_F(LatencyStatsTest, EmptyReportsZeroCount) {
  EXPECT_EQ(dut_.count(), 0u);
  EXPECT_EQ(dut_.percentile(50), 0);
  EXPECT_EQ(dut_.max(), 0);
}

TEST_F(LatencyStatsTest, SmallValuesAreExact) {
  for (int64_t v = 0; v < LatencyStats::kSubBucketCount; ++v) dut_.record(v);
  EXPECT_EQ(dut_.count(), 128u);
  EXPECT_EQ(dut_.percentile(50), 63);
  EXPECT_EQ(dut_.percentile(100), 127);
  EXPECT_EQ(dut_.percentile(0), 0);
}

TEST_F(LatencyStatsTest, SingleSampleIsExactAtEveryPercentile) {
  dut_.record(123457);
  EXPECT_EQ(dut_.percentile(0), 123457);
  EXPECT_EQ(dut_.percentile(50), 123457);
  EXPECT_EQ(dut_.percentile(99), 123457);
  EXPECT_EQ(dut_.max(), 123457);
}

TEST_F(LatencyStatsTest, BucketsTileTheRangeWithBoundedWidth) {
  // Consecutive buckets must abut and each must be no wider than 1/128 of its lower bound.
  for (std::size_t i = 0; i + 1 < LatencyStats::kBucketCount; ++i) {
    const int64_t lo = LatencyStats::bucketLowerBound(i);
    const int64_t width = LatencyStats::bucketWidth(i);
    ASSERT_EQ(lo + width, LatencyStats::bucketLowerBound(i + 1)) << i;
    ASSERT_EQ(LatencyStats::bucketIndex(lo), i);
    ASSERT_EQ(LatencyStats::bucketIndex(lo + width - 1), i);
    if (lo >= LatencyStats::kSubBucketCount) {
      ASSERT_LE(width * 128, lo) << i;
    }
  }
  const std::size_t last = LatencyStats::kBucketCount - 1;
  EXPECT_EQ(LatencyStats::bucketLowerBound(last) + LatencyStats::bucketWidth(last) - 1,
            LatencyStats::kMaxTrackableUs);
  EXPECT_GE(LatencyStats::kMaxTrackableUs, 10'000'000);  // documented range: 1 us .. 10 s
}

TEST_F(LatencyStatsTest, PercentilesMatchSortedReferenceOnRandomData) {
  std::mt19937_64 rng(20240611);
  // Log-uniform over 1 us .. 10 s, the documented range, so every bucket block is exercised.
  std::uniform_real_distribution<double> logUs(0.0, 7.0);
  for (int round = 0; round < 5; ++round) {
    dut_.reset();
    std::vector<int64_t> samples;
    const int n = 1000 + round * 3001;
    for (int i = 0; i < n; ++i) {
      const int64_t v = static_cast<int64_t>(std::pow(10.0, logUs(rng)));
      samples.push_back(v);
      dut_.record(v);
    }
    std::sort(samples.begin(), samples.end());
    ASSERT_EQ(dut_.count(), samples.size());
    EXPECT_EQ(dut_.max(), samples.back());
    EXPECT_EQ(dut_.min(), samples.front());
    for (double p : {0.0, 1.0, 10.0, 25.0, 50.0, 75.0, 90.0, 99.0, 99.9, 100.0}) {
      expectWithinResolution(dut_.percentile(p), referencePercentile(samples, p), p);
    }
  }
}

TEST_F(LatencyStatsTest, PercentilesMatchReferenceOnTypicalFrameLatencies) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> us(8000.0, 1500.0);
  std::vector<int64_t> samples;
  for (int i = 0; i < 600; ++i) {
    const int64_t v = std::max<int64_t>(0, static_cast<int64_t>(us(rng)));
    samples.push_back(v);
    dut_.record(v);
  }
  std::sort(samples.begin(), samples.end());
  for (double p : {50.0, 99.0}) {
    expectWithinResolution(dut_.percentile(p), referencePercentile(samples, p), p);
  }
}

TEST_F(LatencyStatsTest, NegativeSamplesAreCountedApart) {
  dut_.record(-5);
  dut_.record(100);
  EXPECT_EQ(dut_.count(), 1u);
  EXPECT_EQ(dut_.negativeCount(), 1u);
  EXPECT_EQ(dut_.percentile(50), 100);
}

TEST_F(LatencyStatsTest, OverflowIsCountedAndMaxStaysExact) {
  dut_.record(LatencyStats::kMaxTrackableUs + 1000);
  EXPECT_EQ(dut_.overflowCount(), 1u);
  EXPECT_EQ(dut_.max(), LatencyStats::kMaxTrackableUs + 1000);
  EXPECT_EQ(dut_.percentile(100), LatencyStats::kMaxTrackableUs + 1000);
}

TEST_F(LatencyStatsTest, ResetForgetsEverything) {
  dut_.record(10);
  dut_.record(-1);
  dut_.reset();
  EXPECT_EQ(dut_.count(), 0u);
  EXPECT_EQ(dut_.negativeCount(), 0u);
  EXPECT_EQ(dut_.max(), 0);
  dut_.record(500);
  EXPECT_EQ(dut_.percentile(0), 500);
}

TEST_F(LatencyStatsTest, OutOfRangePercentilesAreClamped) {
  dut_.record(10);
  dut_.record(20);
  EXPECT_EQ(dut_.percentile(-5), 10);
  EXPECT_EQ(dut_.percentile(250), 20);
  EXPECT_EQ(dut_.percentile(std::nan("")), 10);
}

class RateMeterTest : public ::testing::Test {
 protected:
  RateMeter dut_;
};

TEST_F(RateMeterTest, RateOverInterval) {
  dut_.restart(1'000'000);
  dut_.add(30);
  dut_.add();
  EXPECT_EQ(dut_.count(), 31u);
  EXPECT_DOUBLE_EQ(dut_.rateHz(1'500'000), 62.0);
}

TEST_F(RateMeterTest, ZeroElapsedGivesZeroNotInfinity) {
  dut_.restart(5);
  dut_.add(10);
  EXPECT_EQ(dut_.rateHz(5), 0.0);
}

TEST_F(RateMeterTest, RestartClearsCount) {
  dut_.restart(0);
  dut_.add(10);
  dut_.restart(100);
  EXPECT_EQ(dut_.count(), 0u);
  EXPECT_EQ(dut_.startUtime(), 100);
}

}  // namespace
}  // namespace edgetrack
