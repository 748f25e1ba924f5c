// SPDX-License-Identifier: Apache-2.0
// Tests of decode(): good buffers decode, truncated / foreign / corrupted ones are refused.
#include "transport/decode.h"

#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "tests/transport/sample_messages.h"

namespace edgetrack {
namespace {

using test::encodeToVector;
using test::expectSame;

template <typename Message>
int decodeVector(const std::vector<uint8_t>& bytes, Message* out) {
  return decode(bytes.data(), bytes.size(), out);
}

TEST(DecodeTest, GoodBuffersDecode) {
  lcmt_pose pose{};
  ASSERT_EQ(decodeVector(encodeToVector(test::samplePose()), &pose), 0);
  expectSame(test::samplePose(), pose);
  lcmt_status status{};
  ASSERT_EQ(decodeVector(encodeToVector(test::sampleStatus()), &status), 0);
  expectSame(test::sampleStatus(), status);
  lcmt_truth truth{};
  ASSERT_EQ(decodeVector(encodeToVector(test::sampleTruth()), &truth), 0);
  expectSame(test::sampleTruth(), truth);
}

TEST(DecodeTest, NullPointersAreRejected) {
  const std::vector<uint8_t> bytes = encodeToVector(test::samplePose());
  lcmt_pose pose{};
  EXPECT_EQ(decode(nullptr, bytes.size(), &pose), -EINVAL);
  EXPECT_EQ(decode(bytes.data(), bytes.size(), static_cast<lcmt_pose*>(nullptr)), -EINVAL);
}

template <typename Message>
void expectEveryTruncationRejected(const Message& msg) {
  const std::vector<uint8_t> bytes = encodeToVector(msg);
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    Message out{};
    ASSERT_EQ(decode(cut.data(), cut.size(), &out), -EMSGSIZE) << "length " << n;
  }
}

TEST(DecodeTest, TruncatedPoseIsRejected) { expectEveryTruncationRejected(test::samplePose()); }
TEST(DecodeTest, TruncatedStatusIsRejected) { expectEveryTruncationRejected(test::sampleStatus()); }
TEST(DecodeTest, TruncatedTruthIsRejected) { expectEveryTruncationRejected(test::sampleTruth()); }

TEST(DecodeTest, TrailingBytesAreRejected) {
  std::vector<uint8_t> bytes = encodeToVector(test::samplePose());
  bytes.push_back(0);
  lcmt_pose out{};
  EXPECT_EQ(decodeVector(bytes, &out), -EMSGSIZE);
}

TEST(DecodeTest, WrongTypeIsRejected) {
  lcmt_pose pose{};
  lcmt_status status{};
  lcmt_truth truth{};
  EXPECT_LT(decodeVector(encodeToVector(test::sampleTruth()), &pose), 0);
  EXPECT_LT(decodeVector(encodeToVector(test::samplePose()), &status), 0);
  EXPECT_LT(decodeVector(encodeToVector(test::sampleStatus()), &truth), 0);
}

TEST(DecodeTest, ForeignFingerprintOfTheRightSizeIsRejected) {
  // Right length, another type's fingerprint: only the fingerprint can tell.
  std::vector<uint8_t> bytes = encodeToVector(test::samplePose());
  const std::vector<uint8_t> truth = encodeToVector(test::sampleTruth());
  std::copy(truth.begin(), truth.begin() + 8, bytes.begin());
  lcmt_pose out{};
  EXPECT_EQ(decodeVector(bytes, &out), -EBADMSG);
}

TEST(DecodeTest, CorruptedFingerprintIsRejected) {
  const std::vector<uint8_t> good = encodeToVector(test::sampleStatus());
  for (std::size_t i = 0; i < 8; ++i) {
    std::vector<uint8_t> bytes = good;
    bytes[i] ^= 0x10;
    lcmt_status out{};
    EXPECT_EQ(decodeVector(bytes, &out), -EBADMSG) << "byte " << i;
  }
}

TEST(DecodeTest, PoseFieldContractsAreChecked) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<lcmt_pose> bad(12, test::samplePose());
  bad[0].position_m[1] = nan;
  bad[1].orientation_wxyz[0] = 2.0;
  bad[2].orientation_wxyz[3] = std::numeric_limits<double>::infinity();
  bad[3].covariance_valid = 7;
  bad[4].covariance[20] = nan;
  bad[5].target_kind = 0;
  bad[6].reprojection_error_px = -1.0;
  bad[7].corner_count = -3;
  bad[8].ambiguity = 1.5;
  bad[9].tag_count = lcmt_pose::MAX_TAGS + 1;
  bad[10].tag_ids[1] = -4;
  bad[11].tag_ids[5] = 9;  // past tag_count
  for (std::size_t i = 0; i < bad.size(); ++i) {
    lcmt_pose out{};
    EXPECT_EQ(decodeVector(encodeToVector(bad[i]), &out), -EDOM) << "case " << i;
  }
}

TEST(DecodeTest, UnknownFlagBitsAreAccepted) {
  lcmt_pose in = test::samplePose();
  in.flags |= 1 << 20;
  lcmt_pose out{};
  EXPECT_EQ(decodeVector(encodeToVector(in), &out), 0);
}

TEST(DecodeTest, StatusFieldContractsAreChecked) {
  std::vector<lcmt_status> bad(6, test::sampleStatus());
  bad[0].state = 0;
  bad[1].state = lcmt_status::STATE_ERROR + 1;
  bad[2].num_targets = lcmt_status::MAX_TARGETS + 1;
  bad[3].target_found_rate[1] = 1.5;
  bad[4].frame_rate_hz = std::numeric_limits<double>::quiet_NaN();
  bad[5].frames_dropped = -1;
  for (std::size_t i = 0; i < bad.size(); ++i) {
    lcmt_status out{};
    EXPECT_EQ(decodeVector(encodeToVector(bad[i]), &out), -EDOM) << "case " << i;
  }
}

TEST(DecodeTest, StatusCameraCountersMustBeNonNegative) {
  std::vector<lcmt_status> bad(7, test::sampleStatus());
  bad[0].time_in_state_us = -1;
  bad[1].camera_losses = -1;
  bad[2].camera_reopens = -1;
  bad[3].camera_open_failures = -1;
  bad[4].camera_last_errno = -19;  // a -errno where the positive errno belongs
  bad[5].camera_last_errno = 4096;
  bad[6].camera_retry_in_us = -1;
  for (std::size_t i = 0; i < bad.size(); ++i) {
    lcmt_status out{};
    EXPECT_EQ(decodeVector(encodeToVector(bad[i]), &out), -EDOM) << "case " << i;
  }
  lcmt_status out{};
  EXPECT_EQ(decodeVector(encodeToVector(test::sampleStatus()), &out), 0);
}

TEST(DecodeTest, TruthFieldContractsAreChecked) {
  std::vector<lcmt_truth> bad(2, test::sampleTruth());
  bad[0].position_m[2] = std::numeric_limits<double>::quiet_NaN();
  bad[1].orientation_wxyz[0] = 0.0;
  for (std::size_t i = 0; i < bad.size(); ++i) {
    lcmt_truth out{};
    EXPECT_EQ(decodeVector(encodeToVector(bad[i]), &out), -EDOM) << "case " << i;
  }
}

TEST(DecodeTest, FusedTargetDecodesAndItsFieldContractsAreChecked) {
  lcmt_fused_target good{};
  ASSERT_EQ(decodeVector(encodeToVector(test::sampleFusedTarget()), &good), 0);
  test::expectSame(good, test::sampleFusedTarget());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<lcmt_fused_target> bad(11, test::sampleFusedTarget());
  bad[0].state = 0;
  bad[1].state = lcmt_fused_target::STATE_LOST + 1;
  bad[2].orientation_wxyz[0] = 2.0;
  bad[3].velocity_mps[1] = nan;
  bad[4].covariance[13] = -1e-3;  // a negative variance on the diagonal
  bad[5].pose_covariance[3] = nan;
  bad[6].acceleration_noise = 0;
  bad[7].lost_after_us = bad[7].coast_after_us;
  bad[8].num_cameras = lcmt_fused_target::MAX_CAMERAS + 1;
  bad[9].camera_ids[5] = 3;  // past num_cameras
  bad[10].acquire_measurements = 0;
  for (std::size_t i = 0; i < bad.size(); ++i) {
    lcmt_fused_target out{};
    EXPECT_EQ(decodeVector(encodeToVector(bad[i]), &out), -EDOM) << "case " << i;
  }
}

TEST(DecodeTest, FusionStatusDecodesAndItsFieldContractsAreChecked) {
  lcmt_fusion_status good{};
  ASSERT_EQ(decodeVector(encodeToVector(test::sampleFusionStatus()), &good), 0);
  test::expectSame(good, test::sampleFusionStatus());
  std::vector<lcmt_fusion_status> bad(8, test::sampleFusionStatus());
  bad[0].num_cameras = lcmt_fusion_status::MAX_CAMERAS + 1;
  bad[1].alive[1] = 2;
  bad[2].clock_uncertainty_us[0] = -1;
  bad[3].measurements_rejected[1] = -1;
  bad[4].num_targets = lcmt_fusion_status::MAX_TARGETS + 1;
  bad[5].target_state[2] = 0;
  bad[6].malformed_messages = -1;
  bad[7].since_last_message_us[0] = -2;
  for (std::size_t i = 0; i < bad.size(); ++i) {
    lcmt_fusion_status out{};
    EXPECT_EQ(decodeVector(encodeToVector(bad[i]), &out), -EDOM) << "case " << i;
  }
}

TEST(DecodeTest, FusionTypesAreNotTakenForEachOther) {
  lcmt_fused_target target{};
  lcmt_fusion_status status{};
  lcmt_pose pose{};
  EXPECT_LT(decodeVector(encodeToVector(test::sampleFusionStatus()), &target), 0);
  EXPECT_LT(decodeVector(encodeToVector(test::sampleFusedTarget()), &status), 0);
  EXPECT_LT(decodeVector(encodeToVector(test::sampleFusedTarget()), &pose), 0);
}

template <typename Message>
void expectRandomCorruptionNeverCrashes(const Message& msg) {
  // Random payload bytes behind a valid fingerprint: decode must return 0 or -EDOM, never crash.
  const std::vector<uint8_t> good = encodeToVector(msg);
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> byte(0, 255);
  int rejected = 0;
  for (int round = 0; round < 2000; ++round) {
    std::vector<uint8_t> bytes = good;
    for (std::size_t i = 8; i < bytes.size(); ++i) bytes[i] = static_cast<uint8_t>(byte(rng));
    Message out{};
    const int rc = decodeVector(bytes, &out);
    ASSERT_TRUE(rc == 0 || rc == -EDOM) << rc;
    rejected += rc < 0;
  }
  // Fully random doubles are almost never a unit quaternion or a valid state.
  EXPECT_GT(rejected, 1900);
}

TEST(DecodeTest, RandomPosePayloadIsHandled) {
  expectRandomCorruptionNeverCrashes(test::samplePose());
}
TEST(DecodeTest, RandomStatusPayloadIsHandled) {
  expectRandomCorruptionNeverCrashes(test::sampleStatus());
}
TEST(DecodeTest, RandomTruthPayloadIsHandled) {
  expectRandomCorruptionNeverCrashes(test::sampleTruth());
}

}  // namespace
}  // namespace edgetrack
