// SPDX-License-Identifier: Apache-2.0
// The master's side of edgetrack-fuser: the latest fused state of each target, predicted to any
// time from a control loop, without locks or allocation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace edgetrack {

/// A target's pose at a master time, predicted by the fuser's constant-velocity model from the
/// latest lcmt_fused_target. World frame; metres, radians, seconds; times are microseconds of the
/// master clock (CLOCK_MONOTONIC of the host edgetrack-fuser runs on).
struct FusedPrediction {
  /// Values of state: lcmt_fused_target::STATE_*.
  static constexpr int8_t kAcquired = 1, kTracking = 2, kCoasting = 3, kLost = 4;

  int32_t targetId = 0;
  /// One of k* at `utime`: do not steer by a coasting target for long, nor by a lost one at all.
  int8_t state = 0;
  /// The time asked for.
  int64_t utime = 0;
  /// The time of the state it was predicted from (the latest accepted exposure).
  int64_t stateUtime = 0;
  /// The exposure of the latest accepted measurement, and how many the track has had.
  int64_t lastAcceptedUtime = 0;
  int32_t acceptedCount = 0;
  /// Origin of the target frame in the world.
  double positionM[3] = {0, 0, 0};
  /// Unit quaternion (w, x, y, z) taking target axes into world axes.
  double orientationWxyz[4] = {1, 0, 0, 0};
  double velocityMps[3] = {0, 0, 0};
  double angularVelocityRadps[3] = {0, 0, 0};
  /// Row-major 6x6 over (x, y, z) [m] and the rotation vector (rx, ry, rz) [rad], world frame,
  /// grown by the process noise from stateUtime to utime.
  double covariance[36] = {};
};

/// Holds the latest lcmt_fused_target of up to kMaxTargets targets and predicts them.
///
/// Two ways to feed it, one at a time: start() runs its own LCM thread on a channel, or the caller
/// hands it every received message with handleMessage() (from one thread: the single writer).
/// predict() may be called from any number of threads at once, at any rate: each target's state
/// sits behind a sequence lock, so a reader never blocks the writer or another reader and never
/// sees a half-written state (it retries the copy, about a microsecond's work at most, while an
/// update is being written). Everything is allocated in the constructor; handleMessage() and
/// predict() allocate nothing.
class FusedTargetClient {
 public:
  static constexpr int kMaxTargets = 32;

  FusedTargetClient();
  /// Stops the LCM thread if one runs.
  ~FusedTargetClient();
  FusedTargetClient(const FusedTargetClient&) = delete;
  FusedTargetClient& operator=(const FusedTargetClient&) = delete;

  /// Decodes one lcmt_fused_target (@p data borrowed for the call) and stores it, unless an
  /// earlier-made state of the target is newer. Messages with FLAG_PREDICTED are refused: predict
  /// from the fuser's own states. @return 0; -EMSGSIZE, -EBADMSG or -EDOM for a buffer that is not
  /// a valid lcmt_fused_target; -EINVAL for a predicted one; -ENOSPC when kMaxTargets other targets
  /// are held already.
  int handleMessage(const uint8_t* data, std::size_t size);

  /// Subscribes to @p channel (default "EDGETRACK_FUSED") on LCM @p url (empty: LCM's default) and
  /// feeds handleMessage from a thread of its own until stop(). @return 0, or -errno with a reason
  /// in *error (if not null).
  int start(const std::string& url, const std::string& channel, std::string* error);
  void stop();

  /// The pose of @p targetId at @p masterUtime. @return false (and *out untouched) if no state of
  /// the target has arrived. Lock-free; allocation-free.
  bool predict(int32_t targetId, int64_t masterUtime, FusedPrediction* out) const;

  /// Messages stored, and messages refused by handleMessage (not valid, predicted, no room).
  int64_t messagesStored() const;
  int64_t messagesRefused() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace edgetrack
