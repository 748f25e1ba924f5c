// SPDX-License-Identifier: Apache-2.0
// Tests of V4l2Source that need no driver: configuration checks and the no-camera paths.
// Streaming, controls and faults are tested against vivid in the VM (v4l2_vivid_test.cpp).
#include "capture/v4l2_source.h"

#include <linux/videodev2.h>

#include <cerrno>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

V4l2SourceConfig config(const std::string& device) {
  V4l2SourceConfig c;
  c.device = device;
  return c;
}

TEST(V4l2SourceTest, RefusesBadConfigurations) {
  std::string error;
  EXPECT_EQ(V4l2Source::create(config(""), &error), nullptr);
  EXPECT_NE(error.find("no device"), std::string::npos) << error;
  V4l2SourceConfig c = config("/dev/video0");
  c.format = PixelFormat::kRgb8;
  EXPECT_EQ(V4l2Source::create(c, &error), nullptr);
  EXPECT_NE(error.find("RGB3"), std::string::npos) << error;
  c = config("/dev/video0");
  c.bufferCount = 1;
  EXPECT_EQ(V4l2Source::create(c, &error), nullptr);
  EXPECT_NE(error.find("buffers"), std::string::npos) << error;
  c = config("/dev/video0");
  c.format = PixelFormat::kYuyv;
  c.width = 641;
  EXPECT_EQ(V4l2Source::create(c, &error), nullptr);
  EXPECT_NE(error.find("even"), std::string::npos) << error;
}

TEST(V4l2SourceTest, MissingCameraIsEnodevWithAMessage) {
  std::string error;
  auto dut_ = V4l2Source::create(config("/dev/video-nonexistent"), &error);
  ASSERT_NE(dut_, nullptr) << error;
  EXPECT_EQ(dut_->start(), -ENODEV);
  EXPECT_NE(std::string(dut_->lastError()).find("/dev/video-nonexistent"), std::string::npos)
      << dut_->lastError();
  FrameView f;
  EXPECT_EQ(dut_->dequeue(f, 0), -EPIPE);
  EXPECT_FALSE(dut_->isStreaming());
  dut_->stop();
  dut_->stop();
}

TEST(V4l2SourceTest, NodeThatIsNotACameraIsRefused) {
  std::string error;
  auto dut_ = V4l2Source::create(config("/dev/null"), &error);
  ASSERT_NE(dut_, nullptr) << error;
  EXPECT_EQ(dut_->start(), -ENOTTY);
  EXPECT_NE(std::string(dut_->lastError()).find("not a V4L2 device"), std::string::npos)
      << dut_->lastError();
}

TEST(V4l2SourceTest, InfoBeforeStartIsTheRequestAndMjpegComesOutGray) {
  V4l2SourceConfig c = config("/dev/video0");
  c.width = 1280;
  c.height = 720;
  c.format = PixelFormat::kMjpeg;
  std::string error;
  auto dut_ = V4l2Source::create(c, &error);
  ASSERT_NE(dut_, nullptr) << error;
  EXPECT_EQ(dut_->info().width, 1280);
  EXPECT_EQ(dut_->info().format, PixelFormat::kGray8);
  EXPECT_EQ(dut_->maxOutstanding(), 2);  // 4 buffers, 2 kept with the driver
}

TEST(V4l2SourceTest, FourccOfSupportedFormats) {
  EXPECT_EQ(v4l2FourccOf(PixelFormat::kGray8), static_cast<uint32_t>(V4L2_PIX_FMT_GREY));
  EXPECT_EQ(v4l2FourccOf(PixelFormat::kYuyv), static_cast<uint32_t>(V4L2_PIX_FMT_YUYV));
  EXPECT_EQ(v4l2FourccOf(PixelFormat::kMjpeg), static_cast<uint32_t>(V4L2_PIX_FMT_MJPEG));
  EXPECT_EQ(v4l2FourccOf(PixelFormat::kRgb8), 0u);
}

}  // namespace
}  // namespace edgetrack
