// SPDX-License-Identifier: Apache-2.0
// Publisher: encode into the preallocated buffer, then one raw publish.
#include "transport/publisher.h"

#include <cerrno>
#include <utility>

namespace edgetrack {

namespace {

template <typename Message>
std::size_t encodedSize() {
  // Every field is fixed-size, so a default message has the size of every message of the type.
  return static_cast<std::size_t>(Message{}.getEncodedSize());
}

}  // namespace

Publisher::Publisher(MessageBus& bus, PublisherChannels channels, int32_t cameraId)
    : bus_(bus),
      channels_(std::move(channels)),
      cameraId_(cameraId),
      poseBuffer_(encodedSize<lcmt_pose>()),
      statusBuffer_(encodedSize<lcmt_status>()),
      truthBuffer_(encodedSize<lcmt_truth>()) {}

int Publisher::fail(int error) {
  ++stats_.failures;
  stats_.lastError = error;
  return error;
}

template <typename Message>
int Publisher::encodeAndPublish(const std::string& channel, const Message& msg,
                                std::vector<uint8_t>& buffer) {
  const int maxLen = static_cast<int>(buffer.size());
  const int len = msg.encode(buffer.data(), 0, maxLen);
  // A different length would mean the type gained a variable-size field: refuse, never resize.
  if (len != maxLen) return fail(len < 0 ? -EMSGSIZE : -EPROTO);
  const int rc = bus_.publish(channel.c_str(), buffer.data(), buffer.size());
  if (rc < 0) return fail(rc);
  return 0;
}

int Publisher::publishPose(const lcmt_pose& msg) {
  if (msg.camera_id != cameraId_) return fail(-EINVAL);
  if ((msg.flags & lcmt_pose::FLAG_FOUND) == 0) return fail(-EINVAL);
  const int rc = encodeAndPublish(channels_.pose, msg, poseBuffer_);
  if (rc == 0) ++stats_.posesPublished;
  return rc;
}

int Publisher::publishStatus(const lcmt_status& msg) {
  if (msg.camera_id != cameraId_) return fail(-EINVAL);
  const int rc = encodeAndPublish(channels_.status, msg, statusBuffer_);
  if (rc == 0) ++stats_.statusPublished;
  return rc;
}

int Publisher::publishTruth(const lcmt_truth& msg) {
  if (msg.camera_id != cameraId_) return fail(-EINVAL);
  const int rc = encodeAndPublish(channels_.truth, msg, truthBuffer_);
  if (rc == 0) ++stats_.truthPublished;
  return rc;
}

int Publisher::publishWorldTruth(const lcmt_truth& msg) {
  if (msg.camera_id != cameraId_) return fail(-EINVAL);
  const int rc = encodeAndPublish(channels_.worldTruth, msg, truthBuffer_);
  if (rc == 0) ++stats_.truthPublished;
  return rc;
}

}  // namespace edgetrack
