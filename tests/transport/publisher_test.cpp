// SPDX-License-Identifier: Apache-2.0
// Tests of Publisher: fixed buffers, exact bytes on a RecordingBus, delivery over memq://.
#include "transport/publisher.h"

#include <gtest/gtest.h>

#include <cerrno>
#include <string>
#include <vector>

#include "common/alloc_counter.h"
#include "tests/transport/sample_messages.h"
#include "transport/decode.h"
#include "transport/lcm_bus.h"
#include "transport/recording_bus.h"

namespace edgetrack {
namespace {

using test::expectSame;
using test::kCameraId;

class PublisherTest : public ::testing::Test {
 protected:
  RecordingBus bus_;
  Publisher dut_{bus_, PublisherChannels{}, kCameraId};
};

TEST_F(PublisherTest, BuffersAreSizedOnceToTheEncodedSize) {
  EXPECT_EQ(dut_.poseBufferSize(), static_cast<std::size_t>(lcmt_pose{}.getEncodedSize()));
  EXPECT_EQ(dut_.statusBufferSize(), static_cast<std::size_t>(lcmt_status{}.getEncodedSize()));
  EXPECT_EQ(dut_.truthBufferSize(), static_cast<std::size_t>(lcmt_truth{}.getEncodedSize()));
  ASSERT_EQ(dut_.publishPose(test::samplePose()), 0);
  EXPECT_EQ(dut_.poseBufferSize(), static_cast<std::size_t>(lcmt_pose{}.getEncodedSize()));
}

TEST_F(PublisherTest, DefaultChannelNames) {
  EXPECT_EQ(dut_.channels().pose, "EDGETRACK_POSE");
  EXPECT_EQ(dut_.channels().status, "EDGETRACK_STATUS");
  EXPECT_EQ(dut_.channels().truth, "EDGETRACK_TRUTH");
  EXPECT_EQ(dut_.cameraId(), kCameraId);
}

TEST_F(PublisherTest, PoseBytesAreTheEncodingAndDecodeBack) {
  const lcmt_pose in = test::samplePose();
  ASSERT_EQ(dut_.publishPose(in), 0);
  ASSERT_EQ(bus_.messages().size(), 1u);
  const auto& msg = bus_.messages()[0];
  EXPECT_EQ(msg.channel, "EDGETRACK_POSE");
  EXPECT_EQ(msg.data, test::encodeToVector(in));
  lcmt_pose out{};
  ASSERT_EQ(decode(msg.data.data(), msg.data.size(), &out), 0);
  expectSame(in, out);
  EXPECT_EQ(dut_.stats().posesPublished, 1u);
}

TEST_F(PublisherTest, StatusBytesAreTheEncodingAndDecodeBack) {
  const lcmt_status in = test::sampleStatus();
  ASSERT_EQ(dut_.publishStatus(in), 0);
  ASSERT_EQ(bus_.messages().size(), 1u);
  const auto& msg = bus_.messages()[0];
  EXPECT_EQ(msg.channel, "EDGETRACK_STATUS");
  EXPECT_EQ(msg.data, test::encodeToVector(in));
  lcmt_status out{};
  ASSERT_EQ(decode(msg.data.data(), msg.data.size(), &out), 0);
  expectSame(in, out);
  EXPECT_EQ(dut_.stats().statusPublished, 1u);
}

TEST_F(PublisherTest, TruthBytesAreTheEncodingAndDecodeBack) {
  const lcmt_truth in = test::sampleTruth();
  ASSERT_EQ(dut_.publishTruth(in), 0);
  ASSERT_EQ(bus_.messages().size(), 1u);
  const auto& msg = bus_.messages()[0];
  EXPECT_EQ(msg.channel, "EDGETRACK_TRUTH");
  EXPECT_EQ(msg.data, test::encodeToVector(in));
  lcmt_truth out{};
  ASSERT_EQ(decode(msg.data.data(), msg.data.size(), &out), 0);
  expectSame(in, out);
  EXPECT_EQ(dut_.stats().truthPublished, 1u);
}

TEST_F(PublisherTest, CustomChannelNamesAreUsed) {
  Publisher custom(bus_, PublisherChannels{"P_CAM3", "S_CAM3", "T_CAM3"}, kCameraId);
  ASSERT_EQ(custom.publishPose(test::samplePose()), 0);
  ASSERT_EQ(custom.publishStatus(test::sampleStatus()), 0);
  ASSERT_EQ(custom.publishTruth(test::sampleTruth()), 0);
  ASSERT_EQ(bus_.messages().size(), 3u);
  EXPECT_EQ(bus_.messages()[0].channel, "P_CAM3");
  EXPECT_EQ(bus_.messages()[1].channel, "S_CAM3");
  EXPECT_EQ(bus_.messages()[2].channel, "T_CAM3");
}

TEST_F(PublisherTest, PoseNotFoundIsRefused) {
  lcmt_pose in = test::samplePose();
  in.flags = lcmt_pose::FLAG_HIGH_REPROJECTION;
  EXPECT_EQ(dut_.publishPose(in), -EINVAL);
  EXPECT_EQ(bus_.calls(), 0u);
  EXPECT_EQ(dut_.stats().failures, 1u);
  EXPECT_EQ(dut_.stats().lastError, -EINVAL);
}

TEST_F(PublisherTest, OtherCamerasMessagesAreRefused) {
  lcmt_pose pose = test::samplePose();
  pose.camera_id = kCameraId + 1;
  lcmt_status status = test::sampleStatus();
  status.camera_id = kCameraId + 1;
  lcmt_truth truth = test::sampleTruth();
  truth.camera_id = kCameraId + 1;
  EXPECT_EQ(dut_.publishPose(pose), -EINVAL);
  EXPECT_EQ(dut_.publishStatus(status), -EINVAL);
  EXPECT_EQ(dut_.publishTruth(truth), -EINVAL);
  EXPECT_EQ(bus_.calls(), 0u);
  EXPECT_EQ(dut_.stats().failures, 3u);
}

TEST_F(PublisherTest, BusFailureIsReturnedAndCounted) {
  bus_.setFailure(-ENOBUFS);
  EXPECT_EQ(dut_.publishPose(test::samplePose()), -ENOBUFS);
  EXPECT_EQ(dut_.stats().failures, 1u);
  EXPECT_EQ(dut_.stats().lastError, -ENOBUFS);
  EXPECT_EQ(dut_.stats().posesPublished, 0u);
  bus_.setFailure(0);
  EXPECT_EQ(dut_.publishPose(test::samplePose()), 0);
  EXPECT_EQ(dut_.stats().failures, 1u);
  EXPECT_EQ(dut_.stats().posesPublished, 1u);
}

// A bus that, like LcmBus over udpm, keeps nothing: only the bytes' size and first byte.
class NonAllocatingBus final : public MessageBus {
 public:
  int publish(const char* channel, const uint8_t* data, std::size_t size) override {
    lastChannel = channel;
    lastSize = size;
    firstByte = size ? data[0] : 0;
    return 0;
  }
  const char* lastChannel = nullptr;
  std::size_t lastSize = 0;
  uint8_t firstByte = 0;
};

TEST(PublisherAllocationTest, PublishingAllocatesNothing) {
  NonAllocatingBus bus;
  // Channel names longer than the small-string buffer, so a per-call std::string would show.
  Publisher dut(bus,
                PublisherChannels{"EDGETRACK_POSE_CAMERA_0003", "EDGETRACK_STATUS_CAMERA_0003",
                                  "EDGETRACK_TRUTH_CAMERA_0003"},
                kCameraId);
  const lcmt_pose pose = test::samplePose();
  const lcmt_status status = test::sampleStatus();
  const lcmt_truth truth = test::sampleTruth();
  ASSERT_EQ(dut.publishPose(pose), 0);  // first call also computes LCM's cached fingerprints
  ASSERT_EQ(dut.publishStatus(status), 0);
  ASSERT_EQ(dut.publishTruth(truth), 0);
  AllocationCounter::start();
  for (int i = 0; i < 100; ++i) {
    ASSERT_EQ(dut.publishPose(pose), 0);
    ASSERT_EQ(dut.publishStatus(status), 0);
    ASSERT_EQ(dut.publishTruth(truth), 0);
  }
  EXPECT_EQ(AllocationCounter::stop(), 0);
  EXPECT_STREQ(bus.lastChannel, "EDGETRACK_TRUTH_CAMERA_0003");
  EXPECT_EQ(bus.lastSize, dut.truthBufferSize());
}

TEST(PublisherLcmTest, PoseOverMemqReachesRawSubscriber) {
  std::string error;
  std::unique_ptr<LcmBus> bus = LcmBus::create("memq://", &error);
  ASSERT_NE(bus, nullptr) << error;
  std::vector<std::vector<uint8_t>> received;
  ASSERT_EQ(bus->subscribeRaw("EDGETRACK_POSE",
                              [&](const char*, const uint8_t* data, std::size_t size, int64_t) {
                                received.emplace_back(data, data + size);
                              }),
            0);
  Publisher dut(*bus, PublisherChannels{}, kCameraId);
  const lcmt_pose in = test::samplePose();
  ASSERT_EQ(dut.publishPose(in), 0);
  ASSERT_EQ(bus->handleTimeout(100), 1);
  ASSERT_EQ(received.size(), 1u);
  lcmt_pose out{};
  ASSERT_EQ(decode(received[0].data(), received[0].size(), &out), 0);
  expectSame(in, out);
}

}  // namespace
}  // namespace edgetrack
