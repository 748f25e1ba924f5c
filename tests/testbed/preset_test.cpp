// SPDX-License-Identifier: Apache-2.0
// Tests of the test-bed presets: parsing, errors, the samples they expand to.
#include "apps/testbed/preset.h"

#include <gtest/gtest.h>

#include <cmath>

namespace edgetrack::testbed {
namespace {

constexpr const char* kMinimal = R"(
name = "t"
[[sweep]]
vary = "distance"
from = 0.2
to = 0.4
steps = 3
positions = [2, 2]
)";

BoardSpec defaultBoard() { return *BoardSpec::parse("9x6:0.005", nullptr); }

TEST(PresetTest, EveryBuiltinParses) {
  const auto names = builtinPresetNames();
  ASSERT_GE(names.size(), 6u);
  for (const auto& n : names) {
    std::string error;
    const auto p = builtinPreset(n, &error);
    ASSERT_TRUE(p.has_value()) << n << ": " << error;
    EXPECT_EQ(p->name, n);
    EXPECT_FALSE(p->description.empty()) << n;
  }
}

TEST(PresetTest, UnknownBuiltinNamesTheOthers) {
  std::string error;
  EXPECT_FALSE(builtinPreset("nope", &error));
  EXPECT_NE(error.find("distance-far"), std::string::npos) << error;
}

TEST(PresetTest, BuiltinSampleCountsAreTheIssues) {
  const CameraModel c = CameraModel::fromVerticalFov(1920, 1080, 60);
  const auto count = [&](const char* n) {
    return expandPreset(*builtinPreset(n, nullptr), c, defaultBoard()).size();
  };
  EXPECT_EQ(count("repeat"), 30u);
  EXPECT_EQ(count("distance"), 900u);
  EXPECT_EQ(count("distance-far"), 900u);
  EXPECT_EQ(count("rotation"), (25u + 25u + 73u) * 36u);
}

TEST(PresetTest, UnknownKeyIsAnErrorWithItsLine) {
  std::string error;
  EXPECT_FALSE(parsePreset(std::string(kMinimal) + "stpes = 3\n", "p.toml", &error));
  EXPECT_EQ(error.rfind("p.toml:", 0), 0u) << error;
  EXPECT_NE(error.find("stpes"), std::string::npos) << error;
}

TEST(PresetTest, BadValuesAreRefused) {
  std::string error;
  EXPECT_FALSE(parsePreset("name = \"t\"\n", "p", &error));
  EXPECT_NE(error.find("sweep"), std::string::npos) << error;
  EXPECT_FALSE(parsePreset("name = \"t\"\n[[sweep]]\nvary = \"sideways\"\n", "p", &error));
  EXPECT_NE(error.find("sideways"), std::string::npos) << error;
  EXPECT_FALSE(
      parsePreset(std::string(kMinimal) + "[realism]\nread_noise_sigma = -1\n", "p", &error));
  EXPECT_NE(error.find("read_noise_sigma"), std::string::npos) << error;
  EXPECT_FALSE(parsePreset(std::string(kMinimal) + "board = \"8x6:0.005\"\n", "p", &error));
}

TEST(PresetTest, ExpandsTheGridInOrderWithTruthAtTheRequestedPlace) {
  const auto p = parsePreset(kMinimal, "p", nullptr);
  ASSERT_TRUE(p);
  const CameraModel c = CameraModel::fromVerticalFov(1920, 1080, 60);
  const auto s = expandPreset(*p, c, defaultBoard());
  ASSERT_EQ(s.size(), 12u);
  EXPECT_DOUBLE_EQ(s[0].distanceM, 0.2);
  EXPECT_DOUBLE_EQ(s[4].distanceM, 0.3);
  EXPECT_DOUBLE_EQ(s[11].distanceM, 0.4);
  for (const Sample& x : s) {
    // The board's centre (20 mm, 12.5 mm on the board) lands on (u, v) at the distance.
    const Eigen::Vector3d centre =
        x.truth.orientation * Eigen::Vector3d(0.02, 0.0125, 0) + x.truth.positionM;
    EXPECT_NEAR(centre.z(), x.distanceM, 1e-12);
    EXPECT_NEAR(c.fx * centre.x() / centre.z() + c.cx, x.uPx, 1e-9);
    EXPECT_NEAR(c.fy * centre.y() / centre.z() + c.cy, x.vPx, 1e-9);
  }
  EXPECT_LT(s[0].uPx, s[1].uPx);
  EXPECT_LT(s[0].vPx, s[2].vPx);
}

TEST(PresetTest, EveryBoardCornerOfEveryBuiltinSampleIsInView) {
  const CameraModel c = CameraModel::fromVerticalFov(1920, 1080, 60);
  for (const auto& n : builtinPresetNames()) {
    for (const Sample& x : expandPreset(*builtinPreset(n, nullptr), c, defaultBoard())) {
      for (double bx : {-0.01, 0.05}) {
        for (double by : {-0.01, 0.035}) {
          const Eigen::Vector3d p =
              x.truth.orientation * Eigen::Vector3d(bx, by, 0) + x.truth.positionM;
          const double u = c.fx * p.x() / p.z() + c.cx;
          const double v = c.fy * p.y() / p.z() + c.cy;
          ASSERT_TRUE(u >= 0 && u <= 1919 && v >= 0 && v <= 1079)
              << n << " sample " << x.index << " corner at " << u << ", " << v;
        }
      }
    }
  }
}

TEST(PresetTest, SeedsDifferPerSampleAndRepeatAcrossExpansions) {
  const auto p = builtinPreset("calibration", nullptr);
  const CameraModel c = CameraModel::fromVerticalFov(1920, 1080, 60);
  const auto a = expandPreset(*p, c, defaultBoard());
  const auto b = expandPreset(*p, c, defaultBoard());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].seed, b[i].seed);
    EXPECT_EQ(a[i].truth.positionM, b[i].truth.positionM);
    if (i > 0) {
      EXPECT_NE(a[i].seed, a[i - 1].seed);
    }
  }
}

TEST(PresetTest, RealisticProfileTurnsEveryKnob) {
  const Realism r = realismProfile("realistic");
  EXPECT_GT(r.sensor.readNoiseSigma, 0);
  EXPECT_GT(r.sensor.fullWellElectrons, 0);
  EXPECT_GT(r.sensor.defocusSigmaPx, 0);
  EXPECT_GT(r.sensor.motionBlurPx, 0);
  EXPECT_NE(r.sensor.exposure, 1);
  EXPECT_NE(r.sensor.contrast, 1);
  EXPECT_NE(r.distortion[0], 0);
  EXPECT_EQ(r.background, "clutter");
  EXPECT_NE(r.lightDirection[0], 0);
  EXPECT_FALSE(realismProfile("clean").sensor.active());
}

}  // namespace
}  // namespace edgetrack::testbed
