// SPDX-License-Identifier: Apache-2.0
// The fuser's core: edge messages in, fused world-frame targets and the fusion status out.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "edgetrack/lcmt_fused_target.hpp"
#include "edgetrack/lcmt_fusion_status.hpp"
#include "edgetrack/lcmt_pose.hpp"
#include "edgetrack/lcmt_status.hpp"
#include "fuser/fuser_config.h"
#include "fusion/clock_sync.h"
#include "fusion/pose_filter.h"
#include "transport/message_bus.h"

namespace edgetrack {

/// What happened to one camera's messages, totals since start.
struct FuserCameraCounters {
  int64_t poses = 0;          ///< well-formed pose messages from the camera
  int64_t statuses = 0;       ///< well-formed status messages from the camera
  int64_t accepted = 0;       ///< measurements that started a track or were accepted
  int64_t rejected = 0;       ///< failed the filter's gate
  int64_t outOfSequence = 0;  ///< older than an earlier measurement of the target: re-run
  int64_t tooLate = 0;        ///< older than the filter's history: dropped
  int64_t invalid = 0;        ///< refused by the filter (non-finite, bad covariance)
  int64_t noClock = 0;        ///< dropped: no valid clock estimate for the camera (yet)
  /// Dropped before anything else: farther than kMaxPoseRangeM from the camera.
  int64_t implausible = 0;
  /// Dropped before anything else: sequence not above the camera's last for the target (a
  /// second publisher with this camera id, or a replay); a restart after camera_timeout_s of
  /// silence is not counted.
  int64_t sequenceBackwards = 0;
};

/// One fuser: routes each edge message to its camera, puts it on the master's clock with the
/// camera's ClockSync, maps poses into the world with the camera's extrinsics, feeds the target's
/// PoseFilter, and publishes lcmt_fused_target on every change of a target, lcmt_fusion_status
/// every status period and whenever a camera goes dead or comes back, and, if configured, every
/// target's predicted state at a fixed rate.
///
/// Time is the caller's: every call takes the master clock's now (CLOCK_MONOTONIC microseconds
/// in the daemon, anything in a test), so tests run without sleeping.
///
/// Everything is sized in the constructor (cameras, FuserConfig::kMaxTargets filters, decoded and
/// outgoing messages, encode buffers); onMessage and tick do not allocate. Not thread-safe: one
/// thread (the daemon's loop) makes every call.
class FusionCore {
 public:
  /// Poses farther than this from their camera are refused as implausible.
  static constexpr double kMaxPoseRangeM = 100.0;

  /// @p config must have come from parseFuserConfig (valid). @p bus is borrowed and must outlive
  /// the core.
  FusionCore(const FuserConfig& config, MessageBus& bus);
  ~FusionCore();
  FusionCore(const FusionCore&) = delete;
  FusionCore& operator=(const FusionCore&) = delete;

  /// The distinct channels to subscribe to (every camera's pose and status channels).
  const std::vector<std::string>& inputChannels() const { return inputChannelNames_; }

  /// One received message. @p data is borrowed for the call. @p masterUtime: the master clock
  /// when it arrived. Messages on other channels are ignored; ones that fail to decode are
  /// counted as malformed.
  void onMessage(const char* channel, const uint8_t* data, std::size_t size, int64_t masterUtime);

  /// Runs what is due at @p masterUtime: cameras going dead, targets coasting or lost (a
  /// state-change message each), the predicted output, the status. @p wallUtime is
  /// CLOCK_REALTIME, only copied into the status.
  void tick(int64_t masterUtime, int64_t wallUtime);

  /// The master time by which tick() must run next (the earliest of: the next status, the next
  /// predicted output, a camera's timeout, a target's coasting or lost time).
  int64_t nextDeadlineUtime() const;

  // For the daemon's STATUS= line and for tests.
  int cameraCount() const;
  int32_t cameraId(int camera) const;
  bool cameraAlive(int camera, int64_t masterUtime) const;
  const FuserCameraCounters& cameraCounters(int camera) const;
  const ClockSync& cameraClock(int camera) const;
  int targetCount() const { return targetCount_; }
  /// The filter of target @p targetId, or nullptr if it was never seen.
  const PoseFilter* targetFilter(int32_t targetId) const;
  /// Messages that failed to decode, and datagrams the receiver refused (setTransportMalformed).
  int64_t malformedCount() const { return malformed_ + transportMalformed_; }
  /// The receiver's count of datagrams it refused before any message reached onMessage (not
  /// LCM packets, fragments out of bounds), included in malformedCount and the status.
  void setTransportMalformed(int64_t count) { transportMalformed_ = count; }
  int64_t unknownCameraCount() const { return unknownCamera_; }
  int64_t targetOverflowCount() const { return targetOverflow_; }
  int64_t publishFailureCount() const { return publishFailures_; }
  int64_t fusedPublished() const { return fusedSequence_; }
  int64_t statusPublished() const { return statusSequence_; }
  int64_t predictedPublished() const { return predictedSequence_; }
  /// Camera ids whose status reported a period longer than the dead timeout, not yet taken by
  /// takeSlowStatusWarning (one warning per camera, for the daemon's log).
  int takeSlowStatusWarning();

 private:
  struct Camera;
  struct Target;
  struct InputChannel;

  void onPose(Camera& cam, int64_t masterUtime);
  bool admitPose(Camera& cam, int64_t masterUtime);
  void onStatus(Camera& cam, int64_t masterUtime);
  Camera* findCamera(const InputChannel& in, int32_t cameraId);
  Target* findOrAddTarget(int32_t targetId);
  void fillFused(const Target& t, const FilterState& s, int64_t masterUtime, int32_t flags);
  void publishFused(const std::string& channel, std::vector<uint8_t>& buffer);
  void publishStatus(int64_t masterUtime, int64_t wallUtime);
  bool updateAliveness(int64_t masterUtime);  // true if a camera went dead or came back

  FuserConfig config_;
  MessageBus& bus_;
  std::vector<Camera> cameras_;
  std::vector<InputChannel> inputs_;
  std::vector<std::string> inputChannelNames_;
  std::vector<Target> targets_;  // kMaxTargets, the first targetCount_ in use
  int targetCount_ = 0;

  // Decoded into and published from, sized once.
  lcmt_pose pose_{};
  lcmt_status status_{};
  lcmt_fused_target fused_{};
  lcmt_fusion_status fusionStatus_{};
  std::vector<uint8_t> fusedBuffer_;
  std::vector<uint8_t> predictedBuffer_;
  std::vector<uint8_t> statusBuffer_;

  int64_t fusedSequence_ = 0;
  int64_t predictedSequence_ = 0;
  int64_t statusSequence_ = 0;
  int64_t statusPeriodUs_ = 0;
  int64_t predictedPeriodUs_ = 0;
  int64_t cameraTimeoutUs_ = 0;
  bool started_ = false;  // the first tick has set the schedules
  int64_t nextStatusUtime_ = 0;
  int64_t nextPredictedUtime_ = 0;
  int64_t lastStatusUtime_ = 0;

  int64_t malformed_ = 0;
  int64_t transportMalformed_ = 0;
  int64_t unknownCamera_ = 0;
  int64_t targetOverflow_ = 0;
  int64_t publishFailures_ = 0;
};

}  // namespace edgetrack
