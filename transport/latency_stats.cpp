// SPDX-License-Identifier: Apache-2.0
// LatencyStats: bucket arithmetic of the log-linear histogram.
#include "transport/latency_stats.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace edgetrack {

// Layout: bucket 0..127 hold 0..127 exactly (the "exponent 6 and below" block). Each further
// block of 128 buckets covers [2^e, 2^(e+1)) for e = 7..kMaxExponent in steps of 2^(e-7).
std::size_t LatencyStats::bucketIndex(int64_t us) {
  const uint64_t v = static_cast<uint64_t>(std::clamp<int64_t>(us, 0, kMaxTrackableUs));
  if (v < static_cast<uint64_t>(kSubBucketCount)) return static_cast<std::size_t>(v);
  const int exponent = std::bit_width(v) - 1;  // >= kSubBucketBits
  const int shift = exponent - kSubBucketBits;
  const uint64_t sub = (v >> shift) - static_cast<uint64_t>(kSubBucketCount);  // 0..127
  return static_cast<std::size_t>((shift + 1) * kSubBucketCount + static_cast<int64_t>(sub));
}

int64_t LatencyStats::bucketLowerBound(std::size_t index) {
  const int64_t i = static_cast<int64_t>(index);
  if (i < kSubBucketCount) return i;
  const int64_t shift = i / kSubBucketCount - 1;
  const int64_t sub = i % kSubBucketCount;
  return (kSubBucketCount + sub) << shift;
}

int64_t LatencyStats::bucketWidth(std::size_t index) {
  const int64_t i = static_cast<int64_t>(index);
  if (i < kSubBucketCount) return 1;
  return int64_t{1} << (i / kSubBucketCount - 1);
}

void LatencyStats::record(int64_t us) {
  if (us < 0) {
    ++negative_;
    return;
  }
  if (us > kMaxTrackableUs) ++overflow_;
  ++buckets_[bucketIndex(us)];
  if (count_ == 0 || us < min_) min_ = us;
  if (count_ == 0 || us > max_) max_ = us;
  ++count_;
}

int64_t LatencyStats::percentile(double p) const {
  if (count_ == 0) return 0;
  if (!(p > 0.0)) p = 0.0;  // also maps NaN to 0
  if (p > 100.0) p = 100.0;
  // Nearest rank: the ceil(p/100 * n)-th smallest sample, at least the first.
  // p * n first keeps integral ranks exact (99 * 100 / 100, not 0.99 * 100 = 99.000...01); the
  // epsilon absorbs what rounding is left.
  const double exactRank = p * static_cast<double>(count_) / 100.0;
  uint64_t rank = static_cast<uint64_t>(std::ceil(exactRank - 1e-9));
  rank = std::clamp<uint64_t>(rank, 1, count_);
  uint64_t seen = 0;
  for (std::size_t i = 0; i < kBucketCount; ++i) {
    seen += buckets_[i];
    if (seen >= rank) {
      const int64_t mid = bucketLowerBound(i) + (bucketWidth(i) - 1) / 2;
      // The exact extremes beat the bucket midpoint at both ends (p0 == min, p100 == max).
      return std::clamp(mid, min_, max_);
    }
  }
  return max_;
}

void LatencyStats::reset() {
  buckets_.fill(0);
  count_ = 0;
  negative_ = 0;
  overflow_ = 0;
  min_ = 0;
  max_ = 0;
}

}  // namespace edgetrack
