// SPDX-License-Identifier: Apache-2.0
// Encodes edgetrack's LCM messages into buffers sized once and publishes them raw on a MessageBus.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "edgetrack/lcmt_pose.hpp"
#include "edgetrack/lcmt_status.hpp"
#include "edgetrack/lcmt_truth.hpp"
#include "transport/message_bus.h"

namespace edgetrack {

/// Channel names; the defaults are what lcm-spy users and the teleoperation master expect.
struct PublisherChannels {
  std::string pose = "EDGETRACK_POSE";
  std::string status = "EDGETRACK_STATUS";
  std::string truth = "EDGETRACK_TRUTH";
  /// lcmt_truth in the world frame (a synthetic camera placed in a world); see publishWorldTruth.
  std::string worldTruth = "EDGETRACK_WORLD_TRUTH";
};

struct PublisherStats {
  uint64_t posesPublished = 0;
  uint64_t statusPublished = 0;
  uint64_t truthPublished = 0;
  uint64_t failures = 0;  ///< calls that returned < 0, all three kinds together
  int lastError = 0;      ///< -errno of the latest failure, 0 if none yet
};

/// Publishes the messages of one camera. Every buffer and channel name is built in the
/// constructor; the publish calls do not allocate (beyond what the bus does). Not thread-safe.
///
/// The caller fills every field, publish_utime/publish_wall_utime included (monotonicUtime() and
/// wallUtime() of common/clock.h, taken just before the call): the publisher reads no clock, so
/// what a test passes in is exactly what goes on the wire.
class Publisher {
 public:
  /// @p bus is borrowed and must outlive the publisher. @p cameraId is the camera whose messages
  /// this publisher may carry.
  Publisher(MessageBus& bus, PublisherChannels channels, int32_t cameraId);

  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  /// Publishes a found pose on the pose channel.
  /// @return 0; -EINVAL if msg.camera_id is not this publisher's camera or FLAG_FOUND is not set
  ///         (the pose channel carries found poses only); -errno of encoding or of the bus.
  int publishPose(const lcmt_pose& msg);
  /// Publishes on the status channel. @return 0; -EINVAL for another camera's status; -errno.
  int publishStatus(const lcmt_status& msg);
  /// Publishes on the truth channel. @return 0; -EINVAL for another camera's truth; -errno.
  int publishTruth(const lcmt_truth& msg);
  /// Publishes on the world truth channel: the same message, its pose the target's in the world
  /// frame (worldFromCamera * cameraFromTarget). Counted with truthPublished. @return as
  /// publishTruth.
  int publishWorldTruth(const lcmt_truth& msg);

  const PublisherStats& stats() const { return stats_; }
  const PublisherChannels& channels() const { return channels_; }
  int32_t cameraId() const { return cameraId_; }
  /// Bytes of each encode buffer: the (constant) encoded size of the fixed-size message.
  std::size_t poseBufferSize() const { return poseBuffer_.size(); }
  std::size_t statusBufferSize() const { return statusBuffer_.size(); }
  std::size_t truthBufferSize() const { return truthBuffer_.size(); }

 private:
  template <typename Message>
  int encodeAndPublish(const std::string& channel, const Message& msg,
                       std::vector<uint8_t>& buffer);
  int fail(int error);

  MessageBus& bus_;
  PublisherChannels channels_;
  int32_t cameraId_;
  // Sized once from a default message in the constructor and never resized.
  std::vector<uint8_t> poseBuffer_;
  std::vector<uint8_t> statusBuffer_;
  std::vector<uint8_t> truthBuffer_;
  PublisherStats stats_;
};

}  // namespace edgetrack
