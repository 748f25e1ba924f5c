// SPDX-License-Identifier: Apache-2.0
// Tests of the libcamera source's error paths. Nothing here can feed it frames: these machines
// have no camera that libcamera 0.0.3 supports, so streaming itself is untested (see README).
#include "capture/libcamera_source.h"

#include <cerrno>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

bool cameraPresent() {
  std::string error;
  return !listLibcameraCameras(&error).empty();
}

TEST(LibcameraSourceTest, RefusesBadConfigurations) {
  std::string error;
  LibcameraSourceConfig c;
  c.format = PixelFormat::kMjpeg;
  EXPECT_EQ(LibcameraSource::create(c, &error), nullptr);
  EXPECT_NE(error.find("MJPG"), std::string::npos) << error;
  c = LibcameraSourceConfig{};
  c.width = 0;
  EXPECT_EQ(LibcameraSource::create(c, &error), nullptr);
  c = LibcameraSourceConfig{};
  c.bufferCount = 100;
  EXPECT_EQ(LibcameraSource::create(c, &error), nullptr);
}

TEST(LibcameraSourceTest, NoCameraIsEnodevWithAMessageAndCanBeRetried) {
  if (cameraPresent()) GTEST_SKIP() << "a libcamera camera is present; this case needs none";
  std::string error;
  auto dut_ = LibcameraSource::create(LibcameraSourceConfig{}, &error);
  ASSERT_NE(dut_, nullptr) << error;
  EXPECT_EQ(dut_->start(), -ENODEV);
  EXPECT_NE(std::string(dut_->lastError()).find("no camera"), std::string::npos)
      << dut_->lastError();
  FrameView f;
  EXPECT_EQ(dut_->dequeue(f, 0), -EPIPE);
  // A second try (the daemon retries with backoff) gives the same answer, not a crash: libcamera
  // allows one camera manager at a time, so the first must have been shut down cleanly.
  EXPECT_EQ(dut_->start(), -ENODEV);
  dut_->stop();
  dut_->stop();
}

TEST(LibcameraSourceTest, UnknownCameraIdIsEnodev) {
  if (cameraPresent()) GTEST_SKIP() << "a libcamera camera is present; this case needs none";
  LibcameraSourceConfig c;
  c.cameraId = "/base/soc/i2c0mux/i2c@1/imx219@10";
  std::string error;
  auto dut_ = LibcameraSource::create(c, &error);
  ASSERT_NE(dut_, nullptr) << error;
  EXPECT_EQ(dut_->start(), -ENODEV);
  EXPECT_NE(std::string(dut_->describe()).find("imx219"), std::string::npos);
}

TEST(LibcameraSourceTest, ListingWithNoCameraIsEmptyNotAnError) {
  std::string error;
  const auto ids = listLibcameraCameras(&error);
  EXPECT_TRUE(error.empty()) << error;
  if (!ids.empty()) GTEST_SKIP() << "a libcamera camera is present";
  EXPECT_TRUE(ids.empty());
}

}  // namespace
}  // namespace edgetrack
