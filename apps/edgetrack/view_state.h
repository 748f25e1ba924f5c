// SPDX-License-Identifier: Apache-2.0
// What `edgetrack view` knows: the latest pose, rate and last minute of each target, the status
// and the snapshot, in bounded memory, rendered as the JSON its page reads.
#pragma once

#include <array>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "edgetrack/lcmt_pose.hpp"
#include "edgetrack/lcmt_snapshot.hpp"
#include "edgetrack/lcmt_status.hpp"
#include "edgetrack/lcmt_truth.hpp"

namespace edgetrack {

/// Fed from the LCM thread (the on* calls, with already decoded and checked messages) and read by
/// the HTTP server's threads (stateJson, snapshotJpeg); every call takes one mutex. Memory is
/// bounded: kMaxTargets targets (later ones are counted, not kept), kHistorySamples samples of
/// each, kTruths truths to match, one snapshot.
class ViewState {
 public:
  static constexpr std::size_t kMaxTargets = 16;
  /// One sample per kSampleUs at most over kHistoryUs: 60 s at 10 Hz.
  static constexpr int64_t kHistoryUs = 60'000'000;
  static constexpr int64_t kSampleUs = 100'000;
  static constexpr std::size_t kHistorySamples = kHistoryUs / kSampleUs;
  static constexpr std::size_t kTruths = 512;

  /// @p nowUs: this host's CLOCK_MONOTONIC microseconds at receipt.
  void onPose(const lcmt_pose& pose, int64_t nowUs);
  void onStatus(const lcmt_status& status, int64_t nowUs);
  void onTruth(const lcmt_truth& truth);
  /// Takes the JPEG bytes of @p snapshot (moved out).
  void onSnapshot(lcmt_snapshot& snapshot, int64_t nowUs);
  /// A message on @p channelKind ("pose", "status", "truth", "snapshot") that failed decoding.
  void onMalformed(const char* channelKind);

  /// The page's JSON: targets (id, kind, last pose, rate, age, history), status, snapshot, counts.
  std::string stateJson(int64_t nowUs) const;
  /// The latest snapshot's JPEG; false when none has arrived.
  bool snapshotJpeg(std::string* jpeg) const;

 private:
  struct Sample {
    int64_t utime = 0;  // receipt, this host's clock
    float xMm = 0, yMm = 0, zMm = 0;
    float errMm = -1;  // < 0: no truth matched
  };
  struct Target {
    int32_t id = -1;
    lcmt_pose last{};
    int64_t lastUtime = 0;
    double lastErrMm = -1;
    double lastErrDeg = -1;
    uint64_t poses = 0;
    std::array<int64_t, 64> arrivals{};  // receipt times, a ring, for the rate
    std::size_t arrivalsNext = 0;
    std::array<Sample, kHistorySamples> history{};
    std::size_t historyNext = 0;
    std::size_t historyCount = 0;
  };
  struct Truth {
    int64_t sequence = -1;
    int32_t cameraId = -1;
    int32_t targetId = -1;
    double positionM[3] = {};
    double orientationWxyz[4] = {1, 0, 0, 0};
  };

  Target* targetFor(int32_t id);
  const Truth* findTruth(int64_t sequence, int32_t cameraId, int32_t targetId) const;

  mutable std::mutex mutex_;
  std::vector<Target> targets_;  // reserved to kMaxTargets on first use, never beyond
  uint64_t targetsIgnored_ = 0;
  std::array<Truth, kTruths> truths_{};
  std::size_t truthsNext_ = 0;
  lcmt_status status_{};
  bool haveStatus_ = false;
  int64_t statusUtime_ = 0;
  uint64_t statusCount_ = 0;
  std::string jpeg_;
  int32_t snapshotWidth_ = 0;
  int32_t snapshotHeight_ = 0;
  int32_t snapshotCameraId_ = 0;
  int64_t snapshotSequence_ = 0;
  int64_t snapshotUtime_ = 0;
  uint64_t snapshots_ = 0;
  uint64_t malformedPose_ = 0, malformedStatus_ = 0, malformedTruth_ = 0, malformedSnapshot_ = 0;
};

}  // namespace edgetrack
