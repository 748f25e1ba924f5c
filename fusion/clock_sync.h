// SPDX-License-Identifier: Apache-2.0
// Offset and drift of an edge host's CLOCK_MONOTONIC against the master's clock, from one-way
// stamps.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace edgetrack {

/// What one message from an edge host tells about its clock (lcmt_pose, lcmt_status).
struct ClockSample {
  /// Microseconds, the host's CLOCK_MONOTONIC, taken just before publishing (publish_utime).
  int64_t hostMonotonicUtime = 0;
  /// Microseconds, the host's CLOCK_REALTIME taken with it (publish_wall_utime).
  int64_t hostRealtimeUtime = 0;
  /// Microseconds, the master's clock (the one its physics loop runs on) when the message arrived.
  int64_t masterReceiveUtime = 0;
};

struct ClockSyncOptions {
  /// Slots of the estimation window (1 .. ClockSync::kMaxWindowSamples).
  int windowSamples = 512;
  /// Samples closer than this in host time share one slot, which keeps the one with the smallest
  /// delay: the window then spans windowSamples * mergeSpacingUs whatever the message rate.
  int64_t mergeSpacingUs = 50'000;
  /// Slots older than this (host time, behind the newest) leave the window.
  int64_t maxAgeUs = 60'000'000;
  /// Buckets the window is cut into for the uncertainty figure (2 .. ClockSync::kMaxBuckets).
  int buckets = 16;
  /// Slots needed before the estimate is valid.
  int minSamples = 16;
  /// Below this span of host time the drift is not fitted (taken as 0).
  int64_t minDriftSpanUs = 5'000'000;
  /// Fitted drifts are clamped to +-this; crystal oscillators stay well within 100 ppm.
  double maxDriftPpm = 500;
  /// A sample further than this from the estimated offset is a candidate clock step.
  int64_t stepThresholdUs = 50'000;
  /// Consecutive samples above the envelope by more than stepThresholdUs that make a forward
  /// step (fewer are taken as delay spikes and dropped); 1 .. ClockSync::kMaxPendingSamples.
  /// A sample below the envelope by that much is a backward step at once: no delay does that
  /// (before the estimate is valid it restarts the window without counting a step: the first
  /// samples were late).
  int stepConfirmSamples = 8;
  /// A jump of the host's realtime-minus-monotonic difference larger than this is a realtime step.
  int64_t realtimeStepThresholdUs = 50'000;
  /// The network's minimum one-way delay, if known (measured elsewhere), subtracted from the
  /// offset. One-way stamps cannot observe it: without it the offset includes it.
  int64_t assumedMinDelayUs = 0;

  /// Empty if usable, else which option is out of range.
  std::string validate() const;
};

/// The clock relation at one moment: masterUtime = hostUtime + offsetUs, and the rate at which
/// that offset changes.
struct ClockEstimate {
  bool valid = false;
  /// Host monotonic microseconds the figures refer to (the newest sample's).
  int64_t hostUtime = 0;
  /// Master minus host, microseconds, at hostUtime (assumedMinDelayUs subtracted).
  double offsetUs = 0;
  /// Change of the offset per unit of host time, parts per million (master runs fast: positive).
  double driftPpm = 0;
  /// One-sigma-like figure for offsetUs at hostUtime, microseconds: the RMS height of the
  /// window's bucket minima above the fitted envelope. It does not include the path's minimum
  /// delay, which one-way stamps cannot see.
  double uncertaintyUs = 0;
};

enum class ClockSampleOutcome {
  kUsed,     ///< went into the window
  kHeld,     ///< far above the envelope: held as a possible forward step
  kStepped,  ///< a clock step: the window restarted from this sample (and those held)
};

/// Per edge host: estimates its CLOCK_MONOTONIC's offset and drift against the master's clock
/// from one-way stamps. Each sample's (master receive - host publish) is the offset plus a delay
/// that is never negative, so the estimate follows the lower envelope of those differences over
/// a window: the line under all of them that lies highest at the window's mean host time (the
/// linear-programming estimator of one-way clock skew), through the edge of the points' lower
/// convex hull that spans that mean. Delay spikes lie above it and cannot pull it.
///
/// Steps: a sample far below the envelope, or stepConfirmSamples in a row far above it, restart
/// the window (the host rebooted or suspended, the master's clock was reset), and are counted.
/// The host's realtime-minus-monotonic difference is watched too: a jump is a realtime step (NTP
/// set the host's wall clock), counted; it does not touch this monotonic estimate.
///
/// All storage is fixed at construction; addSample and the queries never allocate. Not
/// thread-safe: one owner feeds and reads it.
class ClockSync {
 public:
  static constexpr int kMaxWindowSamples = 1024;
  static constexpr int kMaxBuckets = 64;
  static constexpr int kMaxPendingSamples = 32;

  /// `options` should pass validate(); the sizes (window, buckets, confirmations, minimum
  /// samples) are clamped into range whatever they are, so storage stays fixed.
  explicit ClockSync(const ClockSyncOptions& options = {});

  ClockSampleOutcome addSample(const ClockSample& sample);
  /// Forgets everything but the counters.
  void reset();

  /// The estimate at the newest sample's host time.
  const ClockEstimate& estimate() const { return estimate_; }
  /// Master time of a host monotonic time by the current estimate (hostUtime itself if none).
  int64_t toMasterUtime(int64_t hostUtime) const;
  /// The uncertainty figure at hostUtime: grows away from the window's centre as the drift's
  /// error accumulates.
  double uncertaintyUsAt(int64_t hostUtime) const;

  /// Newest host realtime minus host monotonic, microseconds (0 before the first sample).
  int64_t hostRealtimeMinusMonotonicUs() const { return realtimeMinusMonotonicUs_; }

  int64_t sampleCount() const { return samples_; }
  /// Samples held as possible steps that turned out to be delay spikes.
  int64_t spikeCount() const { return spikes_; }
  int64_t offsetStepCount() const { return offsetSteps_; }
  int64_t realtimeStepCount() const { return realtimeSteps_; }
  /// Slots now in the window.
  int windowCount() const { return count_; }

 private:
  struct Slot {
    int64_t hostUtime;
    int64_t offsetUtime;  // master receive - host publish
  };

  void restartWith(const Slot* slots, int n);
  void insert(const Slot& slot);
  void recompute();
  const Slot& slotAt(int i) const;  // i = 0 is the oldest

  ClockSyncOptions options_;
  std::array<Slot, kMaxWindowSamples> ring_{};
  int head_ = 0;  // index of the oldest slot
  int count_ = 0;
  std::array<Slot, kMaxPendingSamples> pending_{};
  int pendingCount_ = 0;
  // Scratch of recompute(), sized once: host time (relative) and offset, sorted; the lower hull.
  std::array<double, kMaxWindowSamples> sortedX_{};
  std::array<double, kMaxWindowSamples> sortedY_{};
  std::array<int, kMaxWindowSamples> hull_{};

  // Offsets are stored relative to the first one after a restart, as doubles, so that clocks
  // days apart keep microsecond resolution.
  int64_t baseOffsetUtime_ = 0;
  double interceptUs_ = 0;  // relative offset at estimate_.hostUtime, before assumedMinDelayUs
  double slope_ = 0;        // d offset / d host time
  double meanHostUtime_ = 0;
  double spanUs_ = 0;

  ClockEstimate estimate_;
  bool haveRealtime_ = false;
  int64_t realtimeMinusMonotonicUs_ = 0;
  int64_t samples_ = 0;
  int64_t spikes_ = 0;
  int64_t offsetSteps_ = 0;
  int64_t realtimeSteps_ = 0;
};

}  // namespace edgetrack
