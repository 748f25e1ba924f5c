// SPDX-License-Identifier: Apache-2.0
// Tests of the daemon's configuration parser: defaults, and a clear message for every bad input.
#include "apps/common/config.h"

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

constexpr const char* kMinimal = R"(
[source]
kind = "sim"

[[target]]
id = 1
)";

std::string errorOf(const std::string& text) {
  std::string error;
  EXPECT_FALSE(parseConfig(text, "test.toml", &error).has_value()) << text;
  return error;
}

TEST(ConfigTest, MinimalFileGetsThePrototypeDefaults) {
  std::string error;
  const auto dut_ = parseConfig(kMinimal, "test.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->sim.width, 1920);
  EXPECT_EQ(dut_->sim.height, 1080);
  EXPECT_DOUBLE_EQ(dut_->sim.verticalFovDeg, 60.0);
  ASSERT_EQ(dut_->targets.size(), 1u);
  EXPECT_EQ(dut_->targets[0].innerCornersX, 9);
  EXPECT_EQ(dut_->targets[0].innerCornersY, 6);
  EXPECT_DOUBLE_EQ(dut_->targets[0].squareSizeM, 0.005);
  EXPECT_EQ(dut_->lcm.poseChannel, "EDGETRACK_POSE");
}

TEST(ConfigTest, EffectiveConfigParsesBackToTheSameValues) {
  std::string error;
  auto a = parseConfig(std::string(kMinimal) + "[lcm]\nurl = \"memq://\"\n", "a.toml", &error);
  ASSERT_TRUE(a.has_value()) << error;
  a->sim.fps = 12.5;
  a->targets[0].squareSizeM = 0.0125;
  const auto dut_ = parseConfig(formatConfig(*a), "b.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error << "\n" << formatConfig(*a);
  EXPECT_DOUBLE_EQ(dut_->sim.fps, 12.5);
  EXPECT_DOUBLE_EQ(dut_->targets[0].squareSizeM, 0.0125);
  EXPECT_EQ(dut_->lcm.url, "memq://");
}

TEST(ConfigTest, UnknownKeyIsRefusedWithItsLine) {
  const std::string e = errorOf(std::string(kMinimal) + "squaresize_m = 0.005\n");
  EXPECT_NE(e.find("test.toml:7"), std::string::npos) << e;
  EXPECT_NE(e.find("target[0].squaresize_m"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
}

TEST(ConfigTest, UnknownTopLevelTableIsRefused) {
  const std::string e = errorOf(std::string(kMinimal) + "[camrea]\ncalibration = \"x.yaml\"\n");
  EXPECT_NE(e.find("camrea"), std::string::npos) << e;
}

TEST(ConfigTest, ZeroSquareSizeIsRefused) {
  const std::string e = errorOf(std::string(kMinimal) + "square_size_m = 0\n");
  EXPECT_NE(e.find("target[0].square_size_m"), std::string::npos) << e;
  EXPECT_NE(e.find("> 0"), std::string::npos) << e;
}

TEST(ConfigTest, NanIsRefused) {
  const std::string e = errorOf(std::string(kMinimal) + "square_size_m = nan\n");
  EXPECT_NE(e.find("square_size_m"), std::string::npos) << e;
  EXPECT_NE(e.find("finite"), std::string::npos) << e;
}

TEST(ConfigTest, NonPositiveFrameRateIsRefused) {
  const std::string e =
      errorOf("[source]\nkind = \"sim\"\n[source.sim]\nfps = -3\n[[target]]\nid = 1\n");
  EXPECT_NE(e.find("source.sim.fps"), std::string::npos) << e;
  EXPECT_NE(e.find("test.toml:4"), std::string::npos) << e;
}

TEST(ConfigTest, WrongTypeIsRefused) {
  const std::string e =
      errorOf("[source]\nkind = \"sim\"\n[source.sim]\nwidth = \"wide\"\n[[target]]\nid = 1\n");
  EXPECT_NE(e.find("source.sim.width"), std::string::npos) << e;
  EXPECT_NE(e.find("integer"), std::string::npos) << e;
}

TEST(ConfigTest, SymmetricBoardIsRefusedWithTheReason) {
  const std::string e = errorOf(std::string(kMinimal) + "inner_corners = [8, 6]\n");
  EXPECT_NE(e.find("target[0].inner_corners"), std::string::npos) << e;
  EXPECT_NE(e.find("180"), std::string::npos) << e;
}

TEST(ConfigTest, UnknownSourceKindListsTheKnownOnes) {
  const std::string e = errorOf("[source]\nkind = \"webcam\"\n[[target]]\nid = 1\n");
  EXPECT_NE(e.find("source.kind"), std::string::npos) << e;
  EXPECT_NE(e.find("\"sim\""), std::string::npos) << e;
}

TEST(ConfigTest, MissingTargetsAndSourceAreRefused) {
  EXPECT_NE(errorOf("[source]\nkind = \"sim\"\n").find("target"), std::string::npos);
  EXPECT_NE(errorOf("[[target]]\nid = 1\n").find("source"), std::string::npos);
}

TEST(ConfigTest, DuplicateTargetIdIsRefused) {
  const std::string e = errorOf(std::string(kMinimal) + "[[target]]\nid = 1\n");
  EXPECT_NE(e.find("duplicate target id 1"), std::string::npos) << e;
}

TEST(ConfigTest, SyntaxErrorNamesTheFile) {
  const std::string e = errorOf("[source\nkind = ");
  EXPECT_NE(e.find("test.toml"), std::string::npos) << e;
  EXPECT_NE(e.find("TOML"), std::string::npos) << e;
}

TEST(ConfigTest, MissingFileIsAClearError) {
  std::string error;
  EXPECT_FALSE(loadConfig("/nonexistent/edgetrackd.toml", &error).has_value());
  EXPECT_NE(error.find("cannot open"), std::string::npos) << error;
}

TEST(ConfigTest, CalibrationPathIsRelativeToTheConfigFile) {
  std::string error;
  const auto dut_ = parseConfig(std::string(kMinimal) + "[camera]\ncalibration = \"cam.yaml\"\n",
                                "/etc/edgetrack/edgetrackd.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->calibrationPath, "/etc/edgetrack/cam.yaml");
}

// --- [source] kind = "v4l2" and "libcamera" (issue 5) ---

constexpr const char* kV4l2 = R"(
[camera]
calibration = "cam.yaml"
[source]
kind = "v4l2"
[source.v4l2]
device = "usb-046d_HD_Pro_Webcam_C920-video-index0"
width = 1920
height = 1080
fps = 30
pixel_format = "MJPG"
exposure_us = 8000
gain = 40
[source.v4l2.controls]
focus_absolute = 0
focus_automatic_continuous = false
[[target]]
id = 1
)";

TEST(ConfigV4l2Test, ReadsEveryKey) {
  std::string error;
  const auto dut_ = parseConfig(kV4l2, "test.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->source, SourceKind::kV4l2);
  EXPECT_EQ(dut_->v4l2.device, "usb-046d_HD_Pro_Webcam_C920-video-index0");
  EXPECT_EQ(dut_->v4l2.width, 1920);
  EXPECT_EQ(dut_->v4l2.pixelFormat, "MJPG");
  EXPECT_EQ(dut_->v4l2.exposureUs, 8000);
  EXPECT_EQ(dut_->v4l2.gain, 40);
  ASSERT_EQ(dut_->v4l2.controls.size(), 2u);
  // The automatic-mode switch first, so that the manual value after it is accepted.
  EXPECT_EQ(dut_->v4l2.controls[0].name, "focus_automatic_continuous");
  EXPECT_EQ(dut_->v4l2.controls[0].value, 0);
  EXPECT_EQ(dut_->v4l2.controls[1].name, "focus_absolute");
}

TEST(ConfigV4l2Test, DefaultsLeaveExposureAndGainToTheCamera) {
  std::string error;
  const auto dut_ = parseConfig(
      "[source]\nkind = \"v4l2\"\n[source.v4l2]\ndevice = \"/dev/video0\"\n[[target]]\nid = 1\n",
      "test.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->v4l2.pixelFormat, "GREY");
  EXPECT_EQ(dut_->v4l2.exposureUs, -1);
  EXPECT_EQ(dut_->v4l2.gain, -1);
  EXPECT_EQ(dut_->v4l2.buffers, 4);
}

TEST(ConfigV4l2Test, EffectiveConfigParsesBack) {
  std::string error;
  const auto a = parseConfig(kV4l2, "a.toml", &error);
  ASSERT_TRUE(a.has_value()) << error;
  const auto dut_ = parseConfig(formatConfig(*a), "b.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error << "\n" << formatConfig(*a);
  EXPECT_EQ(dut_->source, SourceKind::kV4l2);
  EXPECT_EQ(dut_->v4l2.device, a->v4l2.device);
  EXPECT_EQ(dut_->v4l2.exposureUs, 8000);
  ASSERT_EQ(dut_->v4l2.controls.size(), 2u);
  EXPECT_EQ(dut_->v4l2.controls[1].name, "focus_absolute");
}

TEST(ConfigV4l2Test, DeviceIsRequired) {
  const std::string e =
      errorOf("[source]\nkind = \"v4l2\"\n[source.v4l2]\nwidth = 640\n[[target]]\nid = 1\n");
  EXPECT_NE(e.find("source.v4l2.device"), std::string::npos) << e;
  EXPECT_NE(e.find("required"), std::string::npos) << e;
  const std::string e2 = errorOf("[source]\nkind = \"v4l2\"\n[[target]]\nid = 1\n");
  EXPECT_NE(e2.find("source.v4l2"), std::string::npos) << e2;
}

TEST(ConfigV4l2Test, UnknownKeyAndUnsupportedFormatAreRefused) {
  const std::string e = errorOf(
      "[source]\nkind = \"v4l2\"\n[source.v4l2]\ndevice = \"/dev/video0\"\nexposure = 5\n"
      "[[target]]\nid = 1\n");
  EXPECT_NE(e.find("source.v4l2.exposure"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("exposure_us"), std::string::npos) << e;  // lists the known keys
  const std::string e2 = errorOf(
      "[source]\nkind = \"v4l2\"\n[source.v4l2]\ndevice = \"/dev/video0\"\n"
      "pixel_format = \"NV12\"\n[[target]]\nid = 1\n");
  EXPECT_NE(e2.find("source.v4l2.pixel_format"), std::string::npos) << e2;
  EXPECT_NE(e2.find("\"MJPG\""), std::string::npos) << e2;
}

TEST(ConfigV4l2Test, ControlValuesMustBeIntegers) {
  const std::string e = errorOf(
      "[source]\nkind = \"v4l2\"\n[source.v4l2]\ndevice = \"/dev/video0\"\n"
      "[source.v4l2.controls]\nbrightness = \"high\"\n[[target]]\nid = 1\n");
  EXPECT_NE(e.find("controls.brightness"), std::string::npos) << e;
  EXPECT_NE(e.find("integer"), std::string::npos) << e;
}

TEST(ConfigV4l2Test, OddWidthWithYuyvAndZeroExposureAreRefused) {
  EXPECT_NE(errorOf("[source]\nkind = \"v4l2\"\n[source.v4l2]\ndevice = \"/dev/video0\"\n"
                    "pixel_format = \"YUYV\"\nwidth = 641\n[[target]]\nid = 1\n")
                .find("even"),
            std::string::npos);
  EXPECT_NE(errorOf("[source]\nkind = \"v4l2\"\n[source.v4l2]\ndevice = \"/dev/video0\"\n"
                    "exposure_us = 0\n[[target]]\nid = 1\n")
                .find("source.v4l2.exposure_us"),
            std::string::npos);
}

TEST(ConfigV4l2Test, ATableOfAnotherKindIsRefused) {
  const std::string e = errorOf(
      "[source]\nkind = \"v4l2\"\n[source.v4l2]\ndevice = \"/dev/video0\"\n[source.sim]\n"
      "fps = 10\n[[target]]\nid = 1\n");
  EXPECT_NE(e.find("source.sim"), std::string::npos) << e;
  EXPECT_NE(e.find("only read when kind"), std::string::npos) << e;
}

TEST(ConfigLibcameraTest, ReadsItsTableAndRefusesUnknownKeys) {
  std::string error;
  const auto dut_ = parseConfig(
      "[source]\nkind = \"libcamera\"\n[source.libcamera]\ncamera_id = \"/base/imx219@10\"\n"
      "width = 1280\nheight = 720\npixel_format = \"NV12\"\n[[target]]\nid = 1\n",
      "test.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->source, SourceKind::kLibcamera);
  EXPECT_EQ(dut_->libcamera.cameraId, "/base/imx219@10");
  EXPECT_EQ(dut_->libcamera.width, 1280);
  EXPECT_EQ(dut_->libcamera.pixelFormat, "NV12");
  const auto back = parseConfig(formatConfig(*dut_), "b.toml", &error);
  ASSERT_TRUE(back.has_value()) << error;
  EXPECT_EQ(back->libcamera.cameraId, "/base/imx219@10");
  const std::string e = errorOf(
      "[source]\nkind = \"libcamera\"\n[source.libcamera]\ncamera = \"x\"\n[[target]]\nid = 1\n");
  EXPECT_NE(e.find("source.libcamera.camera"), std::string::npos) << e;
  EXPECT_NE(e.find("camera_id"), std::string::npos) << e;
}

}  // namespace
}  // namespace edgetrack
