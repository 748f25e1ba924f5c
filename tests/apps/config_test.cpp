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

}  // namespace
}  // namespace edgetrack
