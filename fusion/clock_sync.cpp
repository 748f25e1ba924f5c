// SPDX-License-Identifier: Apache-2.0
// Offset and drift of an edge host's CLOCK_MONOTONIC against the master's clock, from one-way
// stamps.
#include "fusion/clock_sync.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace edgetrack {

std::string ClockSyncOptions::validate() const {
  if (windowSamples < 2 || windowSamples > ClockSync::kMaxWindowSamples)
    return fmt::format("windowSamples must be 2..{}, got {}", ClockSync::kMaxWindowSamples,
                       windowSamples);
  if (buckets < 2 || buckets > ClockSync::kMaxBuckets)
    return fmt::format("buckets must be 2..{}, got {}", ClockSync::kMaxBuckets, buckets);
  if (stepConfirmSamples < 1 || stepConfirmSamples > ClockSync::kMaxPendingSamples)
    return fmt::format("stepConfirmSamples must be 1..{}, got {}", ClockSync::kMaxPendingSamples,
                       stepConfirmSamples);
  if (minSamples < 2 || minSamples > windowSamples)
    return fmt::format("minSamples must be 2..windowSamples, got {}", minSamples);
  if (mergeSpacingUs < 0) return "mergeSpacingUs must be >= 0";
  if (maxAgeUs <= 0) return "maxAgeUs must be > 0";
  if (minDriftSpanUs <= 0) return "minDriftSpanUs must be > 0";
  if (!(maxDriftPpm >= 0)) return "maxDriftPpm must be >= 0";
  if (stepThresholdUs <= 0) return "stepThresholdUs must be > 0";
  if (realtimeStepThresholdUs <= 0) return "realtimeStepThresholdUs must be > 0";
  if (assumedMinDelayUs < 0) return "assumedMinDelayUs must be >= 0";
  return {};
}

ClockSync::ClockSync(const ClockSyncOptions& options) : options_(options) {
  options_.windowSamples = std::clamp(options_.windowSamples, 2, kMaxWindowSamples);
  options_.buckets = std::clamp(options_.buckets, 2, kMaxBuckets);
  options_.stepConfirmSamples = std::clamp(options_.stepConfirmSamples, 1, kMaxPendingSamples);
  options_.minSamples = std::clamp(options_.minSamples, 2, options_.windowSamples);
}

void ClockSync::reset() {
  head_ = 0;
  count_ = 0;
  pendingCount_ = 0;
  baseOffsetUtime_ = 0;
  interceptUs_ = 0;
  slope_ = 0;
  meanHostUtime_ = 0;
  spanUs_ = 0;
  estimate_ = {};
  haveRealtime_ = false;
  realtimeMinusMonotonicUs_ = 0;
}

const ClockSync::Slot& ClockSync::slotAt(int i) const {
  return ring_[static_cast<std::size_t>((head_ + i) % options_.windowSamples)];
}

ClockSampleOutcome ClockSync::addSample(const ClockSample& sample) {
  ++samples_;
  const int64_t realtimeMinusMonotonic = sample.hostRealtimeUtime - sample.hostMonotonicUtime;
  if (haveRealtime_ && std::llabs(realtimeMinusMonotonic - realtimeMinusMonotonicUs_) >
                           options_.realtimeStepThresholdUs)
    ++realtimeSteps_;
  realtimeMinusMonotonicUs_ = realtimeMinusMonotonic;
  haveRealtime_ = true;

  const Slot slot{sample.hostMonotonicUtime, sample.masterReceiveUtime - sample.hostMonotonicUtime};
  if (count_ == 0) {
    restartWith(&slot, 1);
    return ClockSampleOutcome::kUsed;
  }
  const double residualUs =
      static_cast<double>(slot.offsetUtime - baseOffsetUtime_) -
      (interceptUs_ + slope_ * static_cast<double>(slot.hostUtime - estimate_.hostUtime));
  const auto threshold = static_cast<double>(options_.stepThresholdUs);
  if (residualUs < -threshold) {
    // No delay makes a message arrive before it was sent: the clocks' relation changed. Before
    // the estimate is valid it is more likely that the first samples were delayed: restart
    // quietly.
    const bool wasValid = estimate_.valid;
    pendingCount_ = 0;
    restartWith(&slot, 1);
    if (!wasValid) return ClockSampleOutcome::kUsed;
    ++offsetSteps_;
    return ClockSampleOutcome::kStepped;
  }
  if (residualUs > threshold) {
    pending_[static_cast<std::size_t>(pendingCount_++)] = slot;
    if (pendingCount_ < options_.stepConfirmSamples) return ClockSampleOutcome::kHeld;
    restartWith(pending_.data(), pendingCount_);
    pendingCount_ = 0;
    ++offsetSteps_;
    return ClockSampleOutcome::kStepped;
  }
  spikes_ += pendingCount_;
  pendingCount_ = 0;
  insert(slot);
  recompute();
  return ClockSampleOutcome::kUsed;
}

void ClockSync::restartWith(const Slot* slots, int n) {
  head_ = 0;
  count_ = 0;
  baseOffsetUtime_ = slots[0].offsetUtime;
  for (int i = 0; i < n; ++i) insert(slots[i]);
  recompute();
}

void ClockSync::insert(const Slot& slot) {
  const int capacity = options_.windowSamples;
  if (count_ > 0) {
    Slot& newest = ring_[static_cast<std::size_t>((head_ + count_ - 1) % capacity)];
    if (std::llabs(slot.hostUtime - newest.hostUtime) < options_.mergeSpacingUs) {
      if (slot.offsetUtime < newest.offsetUtime) newest = slot;
      return;
    }
  }
  if (count_ == capacity) {
    head_ = (head_ + 1) % capacity;
    --count_;
  }
  ring_[static_cast<std::size_t>((head_ + count_) % capacity)] = slot;
  ++count_;
  while (count_ > 1 && slotAt(0).hostUtime < slot.hostUtime - options_.maxAgeUs) {
    head_ = (head_ + 1) % capacity;
    --count_;
  }
}

void ClockSync::recompute() {
  const int n = count_;
  int64_t newestHost = std::numeric_limits<int64_t>::min();
  for (int i = 0; i < n; ++i) newestHost = std::max(newestHost, slotAt(i).hostUtime);

  // Host times relative to the newest (<= 0), sorted by insertion: the ring is nearly in order.
  double sumX = 0;
  for (int i = 0; i < n; ++i) {
    const Slot& s = slotAt(i);
    const auto x = static_cast<double>(s.hostUtime - newestHost);
    const auto y = static_cast<double>(s.offsetUtime - baseOffsetUtime_);
    int j = i;
    while (j > 0 && (sortedX_[static_cast<std::size_t>(j - 1)] > x ||
                     (sortedX_[static_cast<std::size_t>(j - 1)] == x &&
                      sortedY_[static_cast<std::size_t>(j - 1)] > y))) {
      sortedX_[static_cast<std::size_t>(j)] = sortedX_[static_cast<std::size_t>(j - 1)];
      sortedY_[static_cast<std::size_t>(j)] = sortedY_[static_cast<std::size_t>(j - 1)];
      --j;
    }
    sortedX_[static_cast<std::size_t>(j)] = x;
    sortedY_[static_cast<std::size_t>(j)] = y;
    sumX += x;
  }
  const double* xs = sortedX_.data();
  const double* ys = sortedY_.data();
  const double meanX = sumX / n;
  const double span = -xs[0];

  double slope = 0;
  const bool fitDrift = span >= static_cast<double>(options_.minDriftSpanUs);
  if (fitDrift) {
    // Lower convex hull (monotone chain), then its edge over the mean host time: the line under
    // every point that is highest there, i.e. that minimises the summed delays above it.
    int h = 0;
    for (int i = 0; i < n; ++i) {
      while (h >= 2) {
        const int o = hull_[static_cast<std::size_t>(h - 2)];
        const int a = hull_[static_cast<std::size_t>(h - 1)];
        const double cross = (xs[a] - xs[o]) * (ys[i] - ys[o]) - (ys[a] - ys[o]) * (xs[i] - xs[o]);
        if (cross > 0) break;
        --h;
      }
      hull_[static_cast<std::size_t>(h++)] = i;
    }
    for (int k = 0; k + 1 < h; ++k) {
      const int a = hull_[static_cast<std::size_t>(k)];
      const int b = hull_[static_cast<std::size_t>(k + 1)];
      if (xs[a] <= meanX && meanX <= xs[b] && xs[b] > xs[a]) {
        slope = (ys[b] - ys[a]) / (xs[b] - xs[a]);
        break;
      }
    }
    const double maxSlope = options_.maxDriftPpm * 1e-6;
    slope = std::clamp(slope, -maxSlope, maxSlope);
  }
  // The highest line of that slope under every point (equal to the hull edge's when unclamped).
  double intercept = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) intercept = std::min(intercept, ys[i] - slope * xs[i]);

  // Uncertainty: RMS height above the line of each bucket's lowest point.
  std::array<double, kMaxBuckets> bucketMin{};
  bucketMin.fill(std::numeric_limits<double>::infinity());
  const int buckets = options_.buckets;
  double maxHeight = 0;
  for (int i = 0; i < n; ++i) {
    const double height = ys[i] - (intercept + slope * xs[i]);
    maxHeight = std::max(maxHeight, height);
    const int b =
        span > 0 ? std::min(buckets - 1, static_cast<int>((xs[i] - xs[0]) / span * buckets)) : 0;
    bucketMin[static_cast<std::size_t>(b)] =
        std::min(bucketMin[static_cast<std::size_t>(b)], height);
  }
  double sumSquares = 0;
  int filled = 0;
  for (int b = 0; b < buckets; ++b) {
    const double v = bucketMin[static_cast<std::size_t>(b)];
    if (std::isfinite(v)) {
      sumSquares += v * v;
      ++filled;
    }
  }
  const double uncertainty = filled >= 2 ? std::sqrt(sumSquares / filled) : maxHeight;

  interceptUs_ = intercept;
  slope_ = slope;
  meanHostUtime_ = meanX;
  spanUs_ = fitDrift ? span : 0;
  estimate_.valid = n >= options_.minSamples;
  estimate_.hostUtime = newestHost;
  estimate_.offsetUs = static_cast<double>(baseOffsetUtime_) + intercept -
                       static_cast<double>(options_.assumedMinDelayUs);
  estimate_.driftPpm = slope * 1e6;
  estimate_.uncertaintyUs = uncertainty;
}

int64_t ClockSync::toMasterUtime(int64_t hostUtime) const {
  if (count_ == 0) return hostUtime;
  const double relative = interceptUs_ +
                          slope_ * static_cast<double>(hostUtime - estimate_.hostUtime) -
                          static_cast<double>(options_.assumedMinDelayUs);
  return hostUtime + baseOffsetUtime_ + std::llround(relative);
}

double ClockSync::uncertaintyUsAt(int64_t hostUtime) const {
  const double dx = static_cast<double>(hostUtime - estimate_.hostUtime);
  if (spanUs_ > 0) {
    // The line's ends are each about one uncertainty off: its slope by 2u/span.
    return estimate_.uncertaintyUs * (1 + 2 * std::abs(dx - meanHostUtime_) / spanUs_);
  }
  // Drift not fitted: it may be anything up to maxDriftPpm.
  return estimate_.uncertaintyUs + std::abs(dx) * options_.maxDriftPpm * 1e-6;
}

}  // namespace edgetrack
