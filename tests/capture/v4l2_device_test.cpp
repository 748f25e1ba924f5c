// SPDX-License-Identifier: Apache-2.0
// Tests of the V4L2 device helpers that need no driver: names, keys and device resolution.
// The ioctl paths are tested against vivid in the VM (v4l2_vivid_test.cpp).
#include "capture/v4l2_device.h"

#include <linux/videodev2.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

namespace fs = std::filesystem;

class FakeDevDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("v4l2_device_test." + std::to_string(getpid()));
    fs::create_directories(dir_ / "v4l" / "by-id");
    std::ofstream(dir_ / "video0") << "not a device";
    fs::create_symlink(dir_ / "video0", dir_ / "v4l" / "by-id" / "usb-Acme_Cam-video-index0");
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST(V4l2NamesTest, FourccRoundTrip) {
  EXPECT_EQ(fourccToString(V4L2_PIX_FMT_YUYV), "YUYV");
  EXPECT_EQ(fourccToString(V4L2_PIX_FMT_GREY), "GREY");
  EXPECT_EQ(fourccFromString("MJPG"), static_cast<uint32_t>(V4L2_PIX_FMT_MJPEG));
  EXPECT_EQ(fourccFromString("MJPEG"), 0u);
  EXPECT_EQ(fourccToString(0x01020304), "....");
}

TEST(V4l2NamesTest, ControlKeysFollowV4l2Ctl) {
  EXPECT_EQ(controlKey("Exposure Time, Absolute"), "exposure_time_absolute");
  EXPECT_EQ(controlKey("Brightness"), "brightness");
  EXPECT_EQ(controlKey("  White Balance (Auto)  "), "white_balance_auto");
  EXPECT_EQ(controlKey("Inject V4L2_BUF_FLAG_ERROR"), "inject_v4l2_buf_flag_error");
}

TEST_F(FakeDevDir, ByIdNameResolvesToTheKernelNode) {
  std::string error;
  EXPECT_EQ(resolveV4l2Device("usb-Acme_Cam-video-index0", &error, dir_.string()),
            fs::canonical(dir_ / "video0").string())
      << error;
  EXPECT_EQ(resolveV4l2Device((dir_ / "v4l/by-id/usb-Acme_Cam-video-index0").string(), &error),
            fs::canonical(dir_ / "video0").string());
}

TEST_F(FakeDevDir, NodesThatAreNotV4l2AreNotListed) {
  EXPECT_TRUE(listV4l2Devices(dir_.string()).empty());
}

TEST_F(FakeDevDir, UnknownCardNameSaysNothingIsThere) {
  std::string error;
  EXPECT_EQ(resolveV4l2Device("HD Pro Webcam C920", &error, dir_.string()), "");
  EXPECT_NE(error.find("HD Pro Webcam C920"), std::string::npos) << error;
  EXPECT_NE(error.find("present: none"), std::string::npos) << error;
}

TEST(V4l2DeviceTest, MissingPathIsAClearError) {
  std::string error;
  EXPECT_EQ(resolveV4l2Device("/dev/video-nonexistent", &error), "");
  EXPECT_NE(error.find("no such device"), std::string::npos) << error;
  int err = 0;
  EXPECT_EQ(V4l2Device::open("/dev/video-nonexistent", &error, &err), nullptr);
  EXPECT_EQ(err, -ENOENT);
  EXPECT_NE(error.find("cannot open"), std::string::npos) << error;
}

TEST(V4l2DeviceTest, ANodeThatIsNotV4l2IsRefused) {
  std::string error;
  int err = 0;
  EXPECT_EQ(V4l2Device::open("/dev/null", &error, &err), nullptr);
  EXPECT_EQ(err, -ENOTTY);
  EXPECT_NE(error.find("not a V4L2 device"), std::string::npos) << error;
}

TEST(V4l2DeviceTest, EmptySpecIsRefused) {
  std::string error;
  EXPECT_EQ(resolveV4l2Device("", &error), "");
  EXPECT_FALSE(error.empty());
}

}  // namespace
}  // namespace edgetrack
