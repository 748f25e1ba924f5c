// SPDX-License-Identifier: Apache-2.0
// Tests of FrameLease, the frame view and the pixel-format helpers.
#include "capture/frame_source.h"

#include <vector>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

class CountingSource final : public FrameSource {
 public:
  int start() override { return 0; }
  void stop() override {}
  int dequeue(FrameView& frame, int) override {
    frame = FrameView{};
    frame.slot = next_++;
    return 0;
  }
  void requeue(const FrameView& frame) override { requeued.push_back(frame.slot); }
  SourceInfo info() const override { return {}; }
  SourceCounters counters() const override { return {}; }
  const char* describe() const override { return "counting"; }

  std::vector<uint32_t> requeued;

 private:
  uint32_t next_ = 0;
};

TEST(FrameLeaseTest, RequeuesExactlyOnceOnDestruction) {
  CountingSource source;
  FrameView v;
  source.dequeue(v, 0);
  { FrameLease dut_(source, v); }
  ASSERT_EQ(source.requeued.size(), 1u);
  EXPECT_EQ(source.requeued[0], 0u);
}

TEST(FrameLeaseTest, MoveTransfersOwnership) {
  CountingSource source;
  FrameView v;
  source.dequeue(v, 0);
  FrameLease a(source, v);
  FrameLease dut_(std::move(a));
  EXPECT_FALSE(static_cast<bool>(a));
  EXPECT_TRUE(static_cast<bool>(dut_));
  dut_.release();
  dut_.release();
  EXPECT_EQ(source.requeued.size(), 1u);
}

TEST(FrameLeaseTest, MoveAssignReleasesPreviousFrame) {
  CountingSource source;
  FrameView v0, v1;
  source.dequeue(v0, 0);
  source.dequeue(v1, 0);
  FrameLease dut_(source, v0);
  dut_ = FrameLease(source, v1);
  ASSERT_EQ(source.requeued.size(), 1u);
  EXPECT_EQ(source.requeued[0], 0u);
  dut_.release();
  ASSERT_EQ(source.requeued.size(), 2u);
  EXPECT_EQ(source.requeued[1], 1u);
}

TEST(PixelFormatTest, NamesAndSizes) {
  EXPECT_STREQ(pixelFormatName(PixelFormat::kGray8), "GREY");
  EXPECT_STREQ(pixelFormatName(PixelFormat::kYuyv), "YUYV");
  EXPECT_EQ(bytesPerPixel(PixelFormat::kGray8), 1);
  EXPECT_EQ(bytesPerPixel(PixelFormat::kRgb8), 3);
  EXPECT_EQ(bytesPerPixel(PixelFormat::kYuyv), 2);
  EXPECT_EQ(bytesPerPixel(PixelFormat::kMjpeg), 0);
}

TEST(GroundTruthTest, FindsTargetById) {
  GroundTruth truth;
  truth.count = 2;
  truth.targets[0].targetId = 3;
  truth.targets[1].targetId = 9;
  truth.targets[1].pose.positionM.z() = 0.5;
  ASSERT_NE(truth.find(9), nullptr);
  EXPECT_DOUBLE_EQ(truth.find(9)->pose.positionM.z(), 0.5);
  EXPECT_EQ(truth.find(4), nullptr);
}

TEST(FrameViewTest, DefaultIsInvalid) {
  FrameView v;
  EXPECT_FALSE(v.valid());
  uint8_t px = 0;
  v.data = &px;
  v.width = 1;
  v.height = 1;
  EXPECT_TRUE(v.valid());
}

}  // namespace
}  // namespace edgetrack
