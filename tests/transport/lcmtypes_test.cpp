// SPDX-License-Identifier: Apache-2.0
// Tests of the generated LCM types: fixed sizes, constants that mirror the C++ side, round trips.
#include <gtest/gtest.h>

#include "capture/frame.h"
#include "tests/transport/sample_messages.h"
#include "tracker/observation.h"

namespace edgetrack {
namespace {

using test::expectSame;

// The wire constants must be the tracker's flag bits and sizes, or consumers misread them.
static_assert(lcmt_pose::FLAG_FOUND == obsflags::kFound);
static_assert(lcmt_pose::FLAG_REFINED == obsflags::kRefined);
static_assert(lcmt_pose::FLAG_TRACKED == obsflags::kTracked);
static_assert(lcmt_pose::FLAG_AMBIGUOUS == obsflags::kAmbiguous);
static_assert(lcmt_pose::FLAG_HIGH_REPROJECTION == obsflags::kHighReprojection);
static_assert(lcmt_pose::FLAG_CALIBRATION_MISMATCH == obsflags::kCalibrationMismatch);
static_assert(lcmt_pose::FLAG_GRID_REFINED == obsflags::kGridRefined);
static_assert(lcmt_pose::KIND_CHECKERBOARD == static_cast<int>(TargetKind::kCheckerboard));
static_assert(lcmt_pose::KIND_APRILTAG == static_cast<int>(TargetKind::kAprilTag));
static_assert(lcmt_pose::KIND_TAG_BUNDLE == static_cast<int>(TargetKind::kTagBundle));
static_assert(lcmt_status::MAX_TARGETS == kMaxTargets);
static_assert(sizeof(lcmt_status{}.target_id) / sizeof(int32_t) == kMaxTargets);
static_assert(sizeof(lcmt_status{}.target_found_rate) / sizeof(double) == kMaxTargets);
// The fused target's states are the fusion status's target states, value for value.
static_assert(lcmt_fused_target::STATE_ACQUIRED == lcmt_fusion_status::TARGET_ACQUIRED);
static_assert(lcmt_fused_target::STATE_TRACKING == lcmt_fusion_status::TARGET_TRACKING);
static_assert(lcmt_fused_target::STATE_COASTING == lcmt_fusion_status::TARGET_COASTING);
static_assert(lcmt_fused_target::STATE_LOST == lcmt_fusion_status::TARGET_LOST);
static_assert(sizeof(lcmt_fused_target{}.camera_ids) / sizeof(int32_t) ==
              lcmt_fused_target::MAX_CAMERAS);
static_assert(sizeof(lcmt_fusion_status{}.camera_id) / sizeof(int32_t) ==
              lcmt_fusion_status::MAX_CAMERAS);
static_assert(sizeof(lcmt_fusion_status{}.target_id) / sizeof(int32_t) ==
              lcmt_fusion_status::MAX_TARGETS);

TEST(LcmTypesTest, EncodedSizeIsIndependentOfContent) {
  EXPECT_EQ(lcmt_pose{}.getEncodedSize(), test::samplePose().getEncodedSize());
  EXPECT_EQ(lcmt_status{}.getEncodedSize(), test::sampleStatus().getEncodedSize());
  EXPECT_EQ(lcmt_truth{}.getEncodedSize(), test::sampleTruth().getEncodedSize());
  EXPECT_EQ(lcmt_fused_target{}.getEncodedSize(), test::sampleFusedTarget().getEncodedSize());
  EXPECT_EQ(lcmt_fusion_status{}.getEncodedSize(), test::sampleFusionStatus().getEncodedSize());
}

TEST(LcmTypesTest, FingerprintsDiffer) {
  const int64_t hashes[] = {lcmt_pose::getHash(), lcmt_status::getHash(), lcmt_truth::getHash(),
                            lcmt_fused_target::getHash(), lcmt_fusion_status::getHash()};
  for (std::size_t i = 0; i < std::size(hashes); ++i) {
    for (std::size_t j = 0; j < i; ++j) EXPECT_NE(hashes[i], hashes[j]) << i << " " << j;
  }
}

template <typename Message>
void expectRoundTrip(const Message& in) {
  std::vector<uint8_t> bytes = test::encodeToVector(in);
  Message out{};
  ASSERT_EQ(out.decode(bytes.data(), 0, static_cast<int>(bytes.size())),
            static_cast<int>(bytes.size()));
  expectSame(in, out);
}

TEST(LcmTypesTest, PoseRoundTrip) { expectRoundTrip(test::samplePose()); }
TEST(LcmTypesTest, StatusRoundTrip) { expectRoundTrip(test::sampleStatus()); }
TEST(LcmTypesTest, TruthRoundTrip) { expectRoundTrip(test::sampleTruth()); }
TEST(LcmTypesTest, FusedTargetRoundTrip) { expectRoundTrip(test::sampleFusedTarget()); }
TEST(LcmTypesTest, FusionStatusRoundTrip) { expectRoundTrip(test::sampleFusionStatus()); }

TEST(LcmTypesTest, StatusWithAllTargetsRoundTrip) {
  lcmt_status msg = test::sampleStatus();
  msg.num_targets = lcmt_status::MAX_TARGETS;
  for (int i = 0; i < lcmt_status::MAX_TARGETS; ++i) {
    msg.target_id[i] = 1000 + i;
    msg.target_found_rate[i] = i / 15.0;
  }
  expectRoundTrip(msg);
}

}  // namespace
}  // namespace edgetrack
