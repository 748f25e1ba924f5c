// SPDX-License-Identifier: Apache-2.0
// Fixed-memory latency histogram and event-rate meter behind the 1 Hz status message.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace edgetrack {

/// Log-linear histogram of microsecond latencies (HdrHistogram's layout with 128 sub-buckets per
/// power of two). No allocation: all storage is inline (about 9 KiB), so keep it in a long-lived
/// object, not on a small stack.
///
/// Resolution: values 0..127 us are exact; above, a bucket spans at most 1/128 of its lower bound
/// and percentile() returns the bucket midpoint, so the relative error is at most 1/256 (0.4 %).
/// Values up to kMaxTrackableUs (~16.8 s) are resolved; larger ones are counted in the top bucket
/// (see overflowCount()). max() is exact. Not thread-safe: record and read on one thread.
class LatencyStats {
 public:
  static constexpr int kSubBucketBits = 7;
  static constexpr int64_t kSubBucketCount = int64_t{1} << kSubBucketBits;  // 128
  static constexpr int kMaxExponent = 23;                                   // 2^24 us ~ 16.8 s
  static constexpr int64_t kMaxTrackableUs = (int64_t{1} << (kMaxExponent + 1)) - 1;
  static constexpr std::size_t kBucketCount =
      static_cast<std::size_t>(kSubBucketCount * (kMaxExponent - kSubBucketBits + 2));
  /// Bound on |percentile(p) - exact| / exact, for exact >= 1.
  static constexpr double kRelativeResolution = 1.0 / 256.0;

  /// Adds one sample in microseconds. Negative samples (a clock mix-up upstream) are not added to
  /// the histogram, only counted in negativeCount().
  void record(int64_t us);

  /// Nearest-rank percentile, @p p in [0, 100] (clamped): the smallest recorded value (within the
  /// resolution above) that at least p % of the samples do not exceed. 0 if count() == 0; check
  /// count() first, 0 is not "no latency".
  int64_t percentile(double p) const;

  /// Exact largest sample, 0 if count() == 0.
  int64_t max() const { return max_; }
  /// Exact smallest sample, 0 if count() == 0.
  int64_t min() const { return count_ ? min_ : 0; }
  /// Samples in the histogram (negative ones excluded).
  uint64_t count() const { return count_; }
  uint64_t negativeCount() const { return negative_; }
  /// Samples above kMaxTrackableUs (in count(), resolved only as "at least kMaxTrackableUs").
  uint64_t overflowCount() const { return overflow_; }

  /// Forgets all samples, for the next status interval.
  void reset();

  /// Bucket index of @p us (clamped to [0, kMaxTrackableUs]); exposed for tests.
  static std::size_t bucketIndex(int64_t us);
  /// Smallest value that falls into bucket @p index.
  static int64_t bucketLowerBound(std::size_t index);
  /// Number of values that fall into bucket @p index.
  static int64_t bucketWidth(std::size_t index);

 private:
  std::array<uint32_t, kBucketCount> buckets_{};
  uint64_t count_ = 0;
  uint64_t negative_ = 0;
  uint64_t overflow_ = 0;
  int64_t min_ = 0;
  int64_t max_ = 0;
};

/// Counts events over an interval and reports their rate. Times are microseconds of one clock
/// (CLOCK_MONOTONIC in the daemon), passed in so that tests need no real clock.
class RateMeter {
 public:
  /// Starts a new interval at @p nowUtime with zero events.
  void restart(int64_t nowUtime) {
    startUtime_ = nowUtime;
    count_ = 0;
  }
  void add(uint64_t events = 1) { count_ += events; }
  uint64_t count() const { return count_; }
  int64_t startUtime() const { return startUtime_; }
  /// Events per second since restart(); 0 if no time has passed (rather than dividing by zero).
  double rateHz(int64_t nowUtime) const {
    const int64_t elapsed = nowUtime - startUtime_;
    return elapsed > 0 ? static_cast<double>(count_) * 1e6 / static_cast<double>(elapsed) : 0.0;
  }

 private:
  int64_t startUtime_ = 0;
  uint64_t count_ = 0;
};

}  // namespace edgetrack
