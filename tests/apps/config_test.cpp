// SPDX-License-Identifier: Apache-2.0
// Tests of the daemon's configuration parser: defaults, and a clear message for every bad input.
#include "apps/common/config.h"

#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "tracker/checkerboard_tracker.h"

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

// toml11 read past its buffer while reporting a string that is not UTF-8: refused before it.
TEST(ConfigTest, TextThatIsNotUtf8IsRefused) {
  std::string error;
  EXPECT_FALSE(parseConfig("[lcm]\nurl = 'udpm://\xff'\n", "test.toml", &error).has_value());
  EXPECT_EQ(error, "test.toml:2: not valid UTF-8");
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

TEST(ConfigTest, FastCheckDefaultsOnAndCanBeTurnedOffPerBoard) {
  std::string error;
  const auto on = parseConfig(kMinimal, "test.toml", &error);
  ASSERT_TRUE(on.has_value()) << error;
  EXPECT_TRUE(on->targets[0].fastCheck);
  const auto off = parseConfig(std::string(kMinimal) + "fast_check = false\n", "test.toml", &error);
  ASSERT_TRUE(off.has_value()) << error;
  EXPECT_FALSE(off->targets[0].fastCheck);
  const auto back = parseConfig(formatConfig(*off), "b.toml", &error);
  ASSERT_TRUE(back.has_value()) << error;
  EXPECT_FALSE(back->targets[0].fastCheck);
  EXPECT_NE(errorOf(std::string(kMinimal) + "fast_check = 1\n").find("fast_check"),
            std::string::npos);
}

TEST(ConfigTest, TheBoardDetectorIsOursUnlessOpenCvIsAskedFor) {
  std::string error;
  const auto byDefault = parseConfig(kMinimal, "test.toml", &error);
  ASSERT_TRUE(byDefault) << error;
  EXPECT_EQ(byDefault->targets[0].detector, BoardDetector::kSaddle);
  const auto opencv =
      parseConfig(std::string(kMinimal) + "detector = \"opencv\"\n", "test.toml", &error);
  ASSERT_TRUE(opencv) << error;
  EXPECT_EQ(opencv->targets[0].detector, BoardDetector::kOpenCv);
  // The effective configuration names it, and reads back the same.
  const auto back = parseConfig(formatConfig(*opencv), "back.toml", &error);
  ASSERT_TRUE(back) << error;
  EXPECT_EQ(back->targets[0].detector, BoardDetector::kOpenCv);
  EXPECT_NE(errorOf(std::string(kMinimal) + "detector = \"sb\"\n").find("detector"),
            std::string::npos);
}

TEST(ConfigTest, CentredProfilesThresholdDefaultsToTwelvePixelsAndRoundTrips) {
  std::string error;
  const auto plain = parseConfig(kMinimal, "test.toml", &error);
  ASSERT_TRUE(plain.has_value()) << error;
  EXPECT_DOUBLE_EQ(plain->targets[0].centredProfilesBelowPx, 12.0);
  EXPECT_DOUBLE_EQ(plain->targets[0].centredProfilesBelowPx,
                   CheckerboardOptions{}.centredProfilesBelowPx);
  const auto all = parseConfig(std::string(kMinimal) + "centred_profiles_below_px = 10000.0\n",
                               "t.toml", &error);
  ASSERT_TRUE(all.has_value()) << error;
  EXPECT_DOUBLE_EQ(all->targets[0].centredProfilesBelowPx, 10000.0);
  const auto back = parseConfig(formatConfig(*all), "b.toml", &error);
  ASSERT_TRUE(back.has_value()) << error;
  EXPECT_DOUBLE_EQ(back->targets[0].centredProfilesBelowPx, 10000.0);
  EXPECT_NE(errorOf(std::string(kMinimal) + "centred_profiles_below_px = -1.0\n")
                .find("centred_profiles_below_px"),
            std::string::npos);
}

TEST(ConfigTest, UnknownKeyIsRefusedWithItsLine) {
  const std::string e = errorOf(std::string(kMinimal) + "squaresize_m = 0.005\n");
  EXPECT_NE(e.find("test.toml:7"), std::string::npos) << e;
  EXPECT_NE(e.find("target[0].squaresize_m"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
}

TEST(ConfigTest, BadLcmUrlIsRefusedWithItsLine) {
  const std::string e = errorOf(std::string(kMinimal) +
                                "[lcm]\npose_channel = \"P\"\nurl = \"udpm://10.0.0.1:7667\"\n");
  EXPECT_NE(e.find("test.toml:9: lcm.url:"), std::string::npos) << e;
  EXPECT_NE(e.find("multicast address"), std::string::npos) << e;
  EXPECT_NE(errorOf(std::string(kMinimal) + "[lcm]\nurl = \"bogus\"\n").find("lcm.url"),
            std::string::npos);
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

// --- [source.sim]: a camera placed in a world ---

std::string writeExtrinsics(const std::filesystem::path& dir, int cameraId) {
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "cam.yaml") << "%YAML:1.0\n---\ncamera_id: " << cameraId
                                  << "\ndate: \"2026-01-01\"\nmethod: \"test\"\n"
                                     "position_m: [ 0.5, 0., -1. ]\n"
                                     "orientation_wxyz: [ 1., 0., 0., 0. ]\n";
  return (dir / "config.toml").string();
}

constexpr const char* kWorld = R"(
[daemon]
camera_id = 2
[source]
kind = "sim"
[source.sim]
extrinsics = "cam.yaml"
time_base = "monotonic"
clock_offset_ms = 50
distance_m = 0
[[target]]
id = 1
sim_hidden_s = [3, 6]
[lcm]
world_truth_channel = "W2"
)";

TEST(ConfigSimWorldTest, ReadsTheCameraPoseTimeBaseOffsetAndHiddenStretch) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / "config_world";
  const std::string path = writeExtrinsics(dir, 2);
  std::string error;
  const auto dut_ = parseConfig(kWorld, path, &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->sim.extrinsicsPath, (dir / "cam.yaml").string());
  ASSERT_TRUE(dut_->sim.worldFromCamera.has_value());
  EXPECT_DOUBLE_EQ(dut_->sim.worldFromCamera->positionM.x(), 0.5);
  EXPECT_EQ(dut_->sim.timeBase, "monotonic");
  EXPECT_DOUBLE_EQ(dut_->sim.clockOffsetMs, 50);
  EXPECT_DOUBLE_EQ(dut_->targets[0].simHiddenS[1], 6);
  EXPECT_EQ(dut_->lcm.worldTruthChannel, "W2");
  const auto back = parseConfig(formatConfig(*dut_), path, &error);
  ASSERT_TRUE(back.has_value()) << error << "\n" << formatConfig(*dut_);
  EXPECT_EQ(back->sim.timeBase, "monotonic");
  EXPECT_DOUBLE_EQ(back->sim.clockOffsetMs, 50);
  EXPECT_TRUE(back->sim.worldFromCamera.has_value());
  EXPECT_DOUBLE_EQ(back->targets[0].simHiddenS[0], 3);
}

TEST(ConfigSimWorldTest, DefaultsChangeNothingAndPrintAsBefore) {
  std::string error;
  const auto dut_ = parseConfig(kMinimal, "test.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_FALSE(dut_->sim.worldFromCamera.has_value());
  EXPECT_EQ(dut_->sim.timeBase, "start");
  const std::string text = formatConfig(*dut_);
  EXPECT_EQ(text.find("time_base"), std::string::npos);
  EXPECT_EQ(text.find("world_truth_channel"), std::string::npos);
  EXPECT_EQ(text.find("sim_hidden_s"), std::string::npos);
}

TEST(ConfigSimWorldTest, AnotherCamerasFileAndBadValuesAreRefused) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / "config_world_other";
  const std::string path = writeExtrinsics(dir, 1);
  std::string error;
  EXPECT_FALSE(parseConfig(kWorld, path, &error).has_value());
  EXPECT_NE(error.find("source.sim.extrinsics"), std::string::npos) << error;
  EXPECT_NE(error.find("camera 1's"), std::string::npos) << error;
  EXPECT_NE(errorOf("[source]\nkind = \"sim\"\n[source.sim]\nextrinsics = \"missing.yaml\"\n"
                    "[[target]]\nid = 1\n")
                .find("missing.yaml"),
            std::string::npos);
  EXPECT_NE(errorOf("[source]\nkind = \"sim\"\n[source.sim]\ndistance_m = 0\n[[target]]\nid = 1\n")
                .find("0 only with extrinsics"),
            std::string::npos);
  EXPECT_NE(
      errorOf("[source]\nkind = \"sim\"\n[source.sim]\ntime_base = \"wall\"\n[[target]]\nid = 1\n")
          .find("time_base"),
      std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "sim_hidden_s = [6, 3]\n").find("from <= to"),
            std::string::npos);
}

// --- [source] kind = "v4l2" and "libcamera" ---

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

constexpr const char* kSource = "[source]\nkind = \"sim\"\n";

TEST(ConfigTest, AprilTagRangeBecomesOneTargetPerId) {
  std::string error;
  const auto dut_ = parseConfig(std::string(kSource) + R"(
[[target]]
id = 1
[[target]]
id = 10
kind = "apriltag"
tag_ids = [3, 5]
size_m = 0.05
[[target]]
id = 20
kind = "apriltag"
family = "tag25h9"
tag_id = 3
size_m = 0.02
paper_m = 0.03
[apriltag]
decimate = 1.5
detect_budget_ms = 25
max_cpu_share = 0.4
)",
                                "t.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  ASSERT_EQ(dut_->targets.size(), 5u);
  for (int k = 0; k < 3; ++k) {
    const TargetConfig& t = dut_->targets[1 + k];
    EXPECT_EQ(t.id, 10 + k);
    EXPECT_EQ(t.kind, "apriltag");
    EXPECT_EQ(t.tagId, 3 + k);
    EXPECT_EQ(t.family, TagFamily::kTag36h11);
    EXPECT_DOUBLE_EQ(t.tagSizeM, 0.05);
    EXPECT_DOUBLE_EQ(t.paperM, 0.0625);  // the family's white border by default
  }
  EXPECT_EQ(dut_->targets[4].family, TagFamily::kTag25h9);
  EXPECT_DOUBLE_EQ(dut_->targets[4].paperM, 0.03);
  EXPECT_DOUBLE_EQ(dut_->apriltag.decimate, 1.5);
  EXPECT_DOUBLE_EQ(dut_->apriltag.detectBudgetMs, 25);
  EXPECT_DOUBLE_EQ(dut_->apriltag.maxCpuShare, 0.4);
  // The effective configuration lists every expanded target and reads back the same.
  const auto back = parseConfig(formatConfig(*dut_), "b.toml", &error);
  ASSERT_TRUE(back.has_value()) << error << "\n" << formatConfig(*dut_);
  ASSERT_EQ(back->targets.size(), 5u);
  EXPECT_EQ(back->targets[3].tagId, 5);
  EXPECT_EQ(back->targets[4].family, TagFamily::kTag25h9);
  EXPECT_DOUBLE_EQ(back->apriltag.decimate, 1.5);
  EXPECT_DOUBLE_EQ(back->apriltag.maxCpuShare, 0.4);
}

TEST(ConfigTest, BadAprilTagTargetsAreRefused) {
  const std::string tag = std::string(kSource) + "[[target]]\nid = 2\nkind = \"apriltag\"\n";
  EXPECT_NE(errorOf(tag + "size_m = 0.05\n").find("tag_id"), std::string::npos);
  EXPECT_NE(errorOf(tag + "tag_id = 1\n").find("target[0].size_m"), std::string::npos);
  EXPECT_NE(errorOf(tag + "tag_id = 587\nsize_m = 0.05\n").find("target[0].tag_id"),
            std::string::npos);
  EXPECT_NE(errorOf(tag + "tag_ids = [5, 2]\nsize_m = 0.05\n").find("first <= last"),
            std::string::npos);
  // A board's key on a tag is a mistake, not a default.
  EXPECT_NE(errorOf(tag + "tag_id = 1\nsize_m = 0.05\nsquare_size_m = 0.01\n").find("unknown key"),
            std::string::npos);
  // The same tag twice would publish one detection as two targets.
  const std::string twice = errorOf(tag +
                                    "tag_id = 1\nsize_m = 0.05\n[[target]]\nid = 3\n"
                                    "kind = \"apriltag\"\ntag_ids = [0, 2]\nsize_m = 0.03\n");
  EXPECT_NE(twice.find("already target 2"), std::string::npos) << twice;
  // A range counts one target per id against the 16.
  EXPECT_NE(errorOf(tag + "tag_ids = [0, 16]\nsize_m = 0.05\n").find("at most 16"),
            std::string::npos);
  EXPECT_NE(errorOf(tag + "tag_id = 1\nsize_m = 0.05\n[apriltag]\nmax_hamming = 3\n")
                .find("apriltag.max_hamming"),
            std::string::npos);
}

// toml11 parses nesting recursively: thousands of `[` overflow its stack, so the text is refused
// before it is parsed, naming the file and the line.
TEST(ConfigTest, DeepNestingIsRefusedBeforeParsing) {
  const std::string arrays = errorOf(std::string(kMinimal) + "x = " + std::string(6000, '['));
  EXPECT_NE(arrays.find("test.toml:7:"), std::string::npos) << arrays;
  EXPECT_NE(arrays.find("nested more than 32"), std::string::npos) << arrays;
  std::string tables = std::string(kMinimal) + "x = ";
  for (int i = 0; i < 3000; ++i) tables += "{a = ";
  const std::string inline_ = errorOf(tables);
  EXPECT_NE(inline_.find("nested more than 32"), std::string::npos) << inline_;
  // Brackets in strings and comments are text, and 32 levels are still read.
  const std::string quoted = errorOf(std::string(kMinimal) + "colour = \"" + std::string(100, '[') +
                                     "\" # " + std::string(100, '{') + "\n");
  EXPECT_NE(quoted.find("unknown key"), std::string::npos) << quoted;
  const std::string deep32 =
      errorOf(std::string(kMinimal) + "x = " + std::string(32, '[') + std::string(32, ']') + "\n");
  EXPECT_NE(deep32.find("target[0].x: unknown key"), std::string::npos) << deep32;
}

// A long dotted key costs toml11 time far beyond its length (a minute for 200 KB).
TEST(ConfigTest, VeryLongKeyIsRefusedBeforeParsing) {
  std::string key = "a";
  while (key.size() < 20000) key += ".a";
  const std::string dotted = errorOf(std::string(kMinimal) + key + " = 1\n");
  EXPECT_NE(dotted.find("test.toml:7: a key longer than 1024 bytes"), std::string::npos) << dotted;
  const std::string header = errorOf(std::string(kMinimal) + "[" + key + "]\n");
  EXPECT_NE(header.find("test.toml:7: a key longer than 1024 bytes"), std::string::npos) << header;
  // 1024 bytes, the space before `=` included, are still parsed (and refused as unknown here).
  const std::string longest = "b" + std::string(1022, 'c') + " = 1\n";
  const std::string atLimit = errorOf(std::string(kMinimal) + longest);
  EXPECT_NE(atLimit.find("unknown key"), std::string::npos) << atLimit.substr(0, 200);
  const std::string overLimit = errorOf(std::string(kMinimal) + "b" + longest);
  EXPECT_NE(overLimit.find("a key longer than 1024 bytes"), std::string::npos);
}

// Only a regular file of at most 1 MiB is read: a FIFO would block, /dev/zero never end.
TEST(ConfigTest, OnlyABoundedRegularFileIsRead) {
  const auto dir = std::filesystem::temp_directory_path() / "edgetrack_config_test_files";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::string error;
  EXPECT_FALSE(loadConfig(dir.string(), &error).has_value());
  EXPECT_NE(error.find("is a directory"), std::string::npos) << error;
  EXPECT_FALSE(loadConfig("/dev/zero", &error).has_value());
  EXPECT_NE(error.find("/dev/zero: cannot read: is a device"), std::string::npos) << error;
  const std::string fifo = (dir / "fifo.toml").string();
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_FALSE(loadConfig(fifo, &error).has_value());
  EXPECT_NE(error.find("is a FIFO"), std::string::npos) << error;
  const std::string big = (dir / "big.toml").string();
  std::ofstream(big) << kMinimal << "# " << std::string(1 << 20, 'x') << "\n";
  EXPECT_FALSE(loadConfig(big, &error).has_value());
  EXPECT_NE(error.find("more than the 1048576 bytes allowed"), std::string::npos) << error;
  std::filesystem::remove_all(dir);
}

// Integers are range-checked before they are narrowed, and toml11's saturated overflow is refused.
TEST(ConfigTest, IntegersOutOfRangeAreRefusedNotWrapped) {
  const std::string wrapped = errorOf(std::string(kMinimal) + "inner_corners = [4294967305, 6]\n");
  EXPECT_NE(wrapped.find("test.toml:7: target[0].inner_corners"), std::string::npos) << wrapped;
  EXPECT_NE(wrapped.find("4294967305"), std::string::npos) << wrapped;
  EXPECT_NE(errorOf(std::string(kMinimal) + "inner_corners = [9, -6]\n").find("inner_corners"),
            std::string::npos);
  const std::string saturated =
      errorOf(std::string(kMinimal) + "[source.sim]\nframes = 9223372036854775808\n");
  EXPECT_NE(saturated.find("source.sim.frames"), std::string::npos) << saturated;
  EXPECT_NE(saturated.find("64-bit"), std::string::npos) << saturated;
  const std::string negative =
      errorOf(std::string(kMinimal) + "[daemon]\ncamera_id = -9223372036854775809\n");
  EXPECT_NE(negative.find("daemon.camera_id"), std::string::npos) << negative;
  const std::string ids = errorOf(std::string(kSource) +
                                  "[[target]]\nid = 2\nkind = \"apriltag\"\nsize_m = 0.05\n"
                                  "tag_ids = [0, 9223372036854775808]\n");
  EXPECT_NE(ids.find("tag_ids"), std::string::npos) << ids;
}

// LCM refuses a channel name over 63 bytes at publish time; two message types on one channel
// would be decoded as each other.
TEST(ConfigTest, ChannelNamesAreCheckedAtConfigTime) {
  const std::string lcm = std::string(kMinimal) + "[lcm]\n";
  const std::string longName = errorOf(lcm + "pose_channel = \"" + std::string(64, 'P') + "\"\n");
  EXPECT_NE(longName.find("test.toml:8: lcm.pose_channel: must be at most 63 bytes"),
            std::string::npos)
      << longName;
  std::string error;
  const auto dut_ =
      parseConfig(lcm + "truth_channel = \"" + std::string(63, 'T') + "\"\n", "test.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->lcm.truthChannel.size(), 63u);
  const std::string same = errorOf(lcm + "status_channel = \"EDGETRACK_POSE\"\n");
  EXPECT_NE(same.find("lcm.status_channel: must differ from pose_channel"), std::string::npos)
      << same;
  const std::string truth =
      errorOf(lcm + "pose_channel = \"A\"\nstatus_channel = \"B\"\ntruth_channel = \"B\"\n");
  EXPECT_NE(truth.find("test.toml:10: lcm.truth_channel: must differ from status_channel"),
            std::string::npos)
      << truth;
}

TEST(ConfigTest, TagBundleReadsItsLayoutRelativeToTheConfig) {
  const auto dir = std::filesystem::temp_directory_path() / "edgetrack_config_test_bundle";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "cube.toml")
      << "name = \"cube50\"\n[cube]\nedge_m = 0.05\ntag_size_m = 0.04\n";
  std::ofstream(dir / "bad.toml") << "name = \"bad\"\n[cube]\nedge_m = 0.05\n";
  const std::string bundle = std::string(kSource) + "[[target]]\nid = 7\nkind = \"tag_bundle\"\n";
  std::string error;
  const auto dut_ =
      parseConfig(bundle + "layout = \"cube.toml\"\n", (dir / "d.toml").string(), &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->targets[0].layout.name, "cube50");
  EXPECT_EQ(dut_->targets[0].layout.tags.size(), 6u);
  EXPECT_EQ(dut_->targets[0].layoutPath, (dir / "cube.toml").string());
  // The layout's own error comes through with the layout file's line.
  EXPECT_FALSE(parseConfig(bundle + "layout = \"bad.toml\"\n", (dir / "d.toml").string(), &error));
  EXPECT_NE(error.find("bad.toml"), std::string::npos) << error;
  EXPECT_NE(error.find("tag_size_m"), std::string::npos) << error;
  EXPECT_FALSE(parseConfig(bundle + "layout = \"none.toml\"\n", (dir / "d.toml").string(), &error));
  EXPECT_NE(error.find("cannot open"), std::string::npos) << error;
  EXPECT_NE(errorOf(bundle).find("layout"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace edgetrack
