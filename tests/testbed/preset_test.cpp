// SPDX-License-Identifier: Apache-2.0
// Tests of the test-bed presets: parsing, errors, the samples they expand to.
#include "testbed/preset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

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

// toml11 read past its buffer while reporting a string that is not UTF-8 (found by fuzzing):
// such text is refused before toml11 sees it.
TEST(PresetTest, TextThatIsNotUtf8IsRefusedBeforeTomlParsesIt) {
  std::string error;
  EXPECT_FALSE(parsePreset("'\x8d\x8b'''#!S!:\xb9", "bad.toml", &error).has_value());
  EXPECT_EQ(error, "bad.toml:1: not valid UTF-8");
  for (const char* text : {"name = 'caf\xc3'\n", "\nname = \"\xed\xa0\x80\"\n",
                           "name = \"\xc0\xaf\"\n", "# \xf4\x90\x80\x80\n", "a = '\xe2\x82'"}) {
    EXPECT_FALSE(parsePreset(text, "bad.toml", &error).has_value()) << text;
    EXPECT_NE(error.find("not valid UTF-8"), std::string::npos) << error;
  }
  // Valid UTF-8 gets as far as the schema.
  parsePreset("description = '\xe2\x82\xac \xf0\x9f\x98\x80'\n", "ok.toml", &error);
  EXPECT_EQ(error.find("UTF-8"), std::string::npos) << error;
}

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

TEST(PresetTest, PositionsCanBeOverriddenExceptWhereTheBoardIsRandom) {
  const CameraModel c = presetCamera(*builtinPreset("distance", nullptr));
  auto distance = builtinPreset("distance", nullptr);
  ASSERT_TRUE(overridePositions(*distance, 12, 3));
  const auto s = expandPreset(*distance, c, defaultBoard());
  EXPECT_EQ(s.size(), 25u * 12 * 3);
  EXPECT_LT(s[0].uPx, s[1].uPx);  // x fastest, spread across the frame
  EXPECT_NEAR(s[11].vPx, s[0].vPx, 1e-9);
  EXPECT_GT(s[12].vPx, s[0].vPx);
  // Out of range: refused, and the preset keeps its own.
  auto repeat = builtinPreset("repeat", nullptr);
  EXPECT_FALSE(overridePositions(*repeat, 0, 4));
  EXPECT_FALSE(overridePositions(*repeat, 4, 101));
  EXPECT_EQ(expandPreset(*repeat, c, defaultBoard()).size(), 30u);
  // Blocks that place the board at random or show none keep their counts.
  auto falses = builtinPreset("tag-false", nullptr);
  const std::size_t before = expandPreset(*falses, c, defaultBoard()).size();
  ASSERT_TRUE(overridePositions(*falses, 5, 5));
  EXPECT_EQ(expandPreset(*falses, c, defaultBoard()).size(), before);
}

TEST(PresetTest, EveryPresetFileParses) {
  // The files ctest and the documentation run with --preset-file: a typo in a key must show
  // here, not halfway through a documented command.
  int files = 0;
  for (const char* dir : {"ctest", "ablation"}) {
    for (const auto& e :
         std::filesystem::directory_iterator(std::filesystem::path(EDGETRACK_PRESETS_DIR) / dir)) {
      if (e.path().extension() != ".toml") continue;
      std::string error;
      const auto p = loadPresetFile(e.path().string(), &error);
      EXPECT_TRUE(p) << e.path() << ": " << error;
      ++files;
    }
  }
  EXPECT_GE(files, 14);
}

TEST(PresetTest, ViewAngleIsTheTiltSeenAlongTheLineOfSight) {
  // positions [1, 1] puts the board's centre on the optical axis; [2, 1] off it to either side.
  const auto p = parsePreset(R"(
name = "v"
[[sweep]]
vary = "pitch"
from = -60
to = 60
steps = 5
distance_m = 0.3
positions = [1, 1]
[[sweep]]
vary = "distance"
from = 0.3
to = 0.3
steps = 1
positions = [2, 1]
)",
                             "v", nullptr);
  ASSERT_TRUE(p);
  const CameraModel c = CameraModel::fromVerticalFov(1920, 1080, 60);
  const auto s = expandPreset(*p, c, defaultBoard());
  ASSERT_EQ(s.size(), 7u);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(s[k].viewAngleDeg, std::abs(s[k].pitchDeg), 1e-9);
  for (int k = 5; k < 7; ++k) {
    // Facing the camera's axis, but off it: seen as obliquely as the ray to it is off the axis.
    EXPECT_NEAR(s[k].viewAngleDeg,
                std::atan(std::abs(s[k].uPx - c.cx) / c.fx) * 180 / std::numbers::pi, 1e-9);
    EXPECT_GT(s[k].viewAngleDeg, 10);
  }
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

TEST(PresetTest, CentredProfilesThresholdIsTheDaemonsUnlessSet) {
  std::string error;
  const auto plain = parsePreset(kMinimal, "p", &error);
  ASSERT_TRUE(plain) << error;
  EXPECT_DOUBLE_EQ(plain->centredProfilesBelowPx, 12.0);
  const std::string head = "centred_profiles_below_px = ";
  const auto all = parsePreset(head + "10000.0\n" + kMinimal, "p", &error);
  ASSERT_TRUE(all) << error;
  EXPECT_DOUBLE_EQ(all->centredProfilesBelowPx, 10000.0);
  EXPECT_FALSE(parsePreset(head + "-3.0\n" + kMinimal, "p", &error));
  EXPECT_NE(error.find("centred_profiles_below_px"), std::string::npos) << error;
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
    const auto preset = builtinPreset(n, nullptr);
    if (preset->target != TargetType::kBoard) continue;  // the next test checks tags and cubes
    for (const Sample& x : expandPreset(*preset, c, defaultBoard())) {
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

TEST(PresetTest, EveryTagAndCubeCornerOfEveryBuiltinSampleIsInView) {
  const CameraModel c = CameraModel::fromVerticalFov(1920, 1080, 60);
  int checked = 0;
  for (const auto& n : builtinPresetNames()) {
    const auto preset = builtinPreset(n, nullptr);
    std::vector<Eigen::Vector3d> corners;
    if (preset->target == TargetType::kTag) {
      const double h = presetTagPattern(*preset).paperM / 2;
      for (double x : {-h, h})
        for (double y : {-h, h}) corners.emplace_back(x, y, 0);
    } else if (preset->target == TargetType::kCube) {
      const double h = preset->cube.edgeM / 2;
      for (double x : {-h, h})
        for (double y : {-h, h})
          for (double z : {-h, h}) corners.emplace_back(x, y, z);
    } else {
      continue;
    }
    for (const Sample& x : expandPreset(*preset, c, defaultBoard())) {
      for (const Eigen::Vector3d& o : corners) {
        const Eigen::Vector3d p = x.truth.orientation * o + x.truth.positionM;
        const double u = c.fx * p.x() / p.z() + c.cx;
        const double v = c.fy * p.y() / p.z() + c.cy;
        ASSERT_TRUE(p.z() > 0 && u >= 0 && u <= 1919 && v >= 0 && v <= 1079)
            << n << " sample " << x.index << " corner at " << u << ", " << v;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(PresetTest, TagPresetsHaveTheIssuesShape) {
  const CameraModel c = CameraModel::fromVerticalFov(1920, 1080, 60);
  const auto expand = [&](const char* n) {
    return expandPreset(*builtinPreset(n, nullptr), c, defaultBoard());
  };
  const auto distance = expand("tag-distance");
  ASSERT_FALSE(distance.empty());
  EXPECT_DOUBLE_EQ(distance.front().distanceM, 0.25);
  EXPECT_DOUBLE_EQ(distance.back().distanceM, 2.0);
  // The tag's centre (the tag frame's origin) is the pose: it lands at the distance.
  for (const Sample& x : distance) EXPECT_NEAR(x.truth.positionM.z(), x.distanceM, 1e-12);
  const auto rotation = expand("tag-rotation");
  EXPECT_EQ(rotation.size(), (31u + 31u + 73u) * 9u);
  for (const Sample& x : rotation) {
    EXPECT_TRUE(x.laneStart) << "independent frames: every sample a fresh sighting";
    EXPECT_DOUBLE_EQ(x.distanceM, 0.5);
  }
  const auto cube = expand("cube-turn");
  ASSERT_EQ(cube.size(), 720u);
  // Two continuous sequences (one per turn), each starting once and turning all the way round.
  int starts = 0;
  for (std::size_t i = 0; i < cube.size(); ++i) {
    if (cube[i].laneStart) ++starts;
    if (i > 0 && !cube[i].laneStart) {
      EXPECT_EQ(cube[i].lane, cube[i - 1].lane);
      EXPECT_NEAR(rotationAngleBetween(cube[i].truth.orientation, cube[i - 1].truth.orientation),
                  1.0 * std::numbers::pi / 180, 1e-9);
    }
  }
  EXPECT_EQ(starts, 2);
  const auto empty = expand("tag-false");
  EXPECT_EQ(empty.size(), 10000u);
  for (const Sample& x : empty) EXPECT_EQ(x.varied, SweepAxis::kEmpty);
}

TEST(PresetTest, TagPresetKeysAreChecked) {
  const std::string tag = "name = \"t\"\ntarget = \"tag\"\n";
  const std::string block = "[[sweep]]\nvary = \"pitch\"\nfrom = -80\nto = 80\nsteps = 3\n";
  std::string error;
  EXPECT_TRUE(parsePreset(tag + block, "p", &error)) << error;
  EXPECT_FALSE(parsePreset(tag + "[tag]\nid = 587\n" + block, "p", &error));
  EXPECT_NE(error.find("587"), std::string::npos) << error;
  EXPECT_FALSE(parsePreset(tag + "[tag]\nfamily = \"tag99h1\"\n" + block, "p", &error));
  EXPECT_NE(error.find("family"), std::string::npos) << error;
  EXPECT_FALSE(parsePreset(tag + "[apriltag]\ndecimate = 0.5\n" + block, "p", &error));
  EXPECT_NE(error.find("decimate"), std::string::npos) << error;
  // Only a cube turns beyond +-89 degrees of pitch or yaw.
  const std::string turn = "[[sweep]]\nvary = \"yaw\"\nfrom = 0\nto = 359\nsteps = 4\n";
  EXPECT_FALSE(parsePreset(tag + turn, "p", &error));
  EXPECT_TRUE(parsePreset("name = \"t\"\ntarget = \"cube\"\nsequence = true\n" + turn, "p", &error))
      << error;
  // Empty frames go with target "none", and only they do.
  const std::string empty = "[[sweep]]\nvary = \"empty\"\nscene = \"noise\"\nsteps = 3\n";
  EXPECT_FALSE(parsePreset(tag + empty, "p", &error));
  EXPECT_TRUE(parsePreset("name = \"t\"\ntarget = \"none\"\n" + empty, "p", &error)) << error;
  EXPECT_FALSE(parsePreset("name = \"t\"\ntarget = \"none\"\n" + block, "p", &error));
  EXPECT_FALSE(parsePreset("name = \"t\"\ntarget = \"none\"\n" +
                               std::string("[[sweep]]\nvary = \"empty\"\nscene = \"fog\"\n"),
                           "p", &error));
  EXPECT_NE(error.find("scene"), std::string::npos) << error;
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
