// SPDX-License-Identifier: Apache-2.0
// Tests of the tagged-object layout file: the cube shorthand, explicit tags, and every bad input.
#include "apps/common/tag_layout_file.h"

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

std::string errorOf(const std::string& text) {
  std::string error;
  EXPECT_FALSE(parseTagLayout(text, "obj.toml", &error).has_value()) << text;
  return error;
}

void expectSameTags(const TagLayout& a, const TagLayout& b) {
  ASSERT_EQ(a.tags.size(), b.tags.size());
  EXPECT_EQ(a.family, b.family);
  EXPECT_DOUBLE_EQ(a.cubeEdgeM, b.cubeEdgeM);
  for (std::size_t i = 0; i < a.tags.size(); ++i) {
    EXPECT_EQ(a.tags[i].tagId, b.tags[i].tagId);
    EXPECT_DOUBLE_EQ(a.tags[i].sizeM, b.tags[i].sizeM);
    EXPECT_DOUBLE_EQ(a.tags[i].paperM, b.tags[i].paperM);
    EXPECT_LT((a.tags[i].tagToObject.positionM - b.tags[i].tagToObject.positionM).norm(), 1e-15);
    EXPECT_LT(a.tags[i].tagToObject.orientation.angularDistance(b.tags[i].tagToObject.orientation),
              1e-9);
  }
}

TEST(TagLayoutFileTest, CubeShorthandIsTheReadyMadeCube) {
  std::string error;
  const auto dut_ = parseTagLayout(
      "name = \"c\"\n[cube]\nedge_m = 0.05\ntag_size_m = 0.04\nfirst_id = 6\n", "c.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  expectSameTags(*dut_, cubeLayout("c", TagFamily::kTag36h11, 0.05, 0.04, 6));
}

TEST(TagLayoutFileTest, ExplicitTagsWithEitherRotation) {
  std::string error;
  const auto dut_ = parseTagLayout(R"(
name = "plate"
family = "tagStandard41h12"
[[tag]]
id = 100
size_m = 0.02
position_m = [0.0, 0.0, 0.0]
rotation_wxyz = [1, 0, 0, 0]
[[tag]]
id = 101
size_m = 0.02
paper_m = 0.05
position_m = [0.04, 0.0, 0.0]
rotation_rpy_deg = [0, 0, 90]
)",
                                   "plate.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  ASSERT_EQ(dut_->tags.size(), 2u);
  EXPECT_EQ(dut_->family, TagFamily::kTagStandard41h12);
  EXPECT_DOUBLE_EQ(dut_->tags[0].paperM, 0.02 * 11 / 5);  // its data ring plus a white cell
  EXPECT_DOUBLE_EQ(dut_->tags[1].paperM, 0.05);
  const Eigen::Vector3d x = dut_->tags[1].tagToObject.orientation * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((x - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);  // yaw 90: x turns onto y
}

TEST(TagLayoutFileTest, FormattedLayoutReadsBackToTheSameTags) {
  const TagLayout cube = cubeLayout("cube50", TagFamily::kTag36h11, 0.05, 0.04, 0);
  std::string error;
  const auto dut_ = parseTagLayout(formatTagLayout(cube), "back.toml", &error);
  ASSERT_TRUE(dut_.has_value()) << error << "\n" << formatTagLayout(cube);
  expectSameTags(*dut_, cube);
  EXPECT_EQ(dut_->name, "cube50");
}

TEST(TagLayoutFileTest, BadInputGetsItsLineAndKey) {
  const std::string tag = "[[tag]]\nid = 1\nsize_m = 0.03\nposition_m = [0, 0, 0]\n";
  EXPECT_NE(errorOf("name = \"x\"\n").find("[cube]"), std::string::npos);
  EXPECT_NE(errorOf(tag).find("rotation"), std::string::npos);
  const std::string both = errorOf(tag + "rotation_wxyz = [1,0,0,0]\nrotation_rpy_deg = [0,0,0]\n");
  EXPECT_NE(both.find("not both"), std::string::npos) << both;
  const std::string norm = errorOf(tag + "rotation_wxyz = [0.5, 0, 0, 0]\n");
  EXPECT_NE(norm.find("obj.toml:5"), std::string::npos) << norm;
  EXPECT_NE(norm.find("tag[0].rotation_wxyz"), std::string::npos) << norm;
  const std::string family = errorOf("family = \"tag36h10\"\n" + tag);
  EXPECT_NE(family.find("family"), std::string::npos) << family;
  const std::string id = errorOf(
      "family = \"tag16h5\"\n[[tag]]\nid = 30\nsize_m = 0.03\n"
      "position_m = [0,0,0]\nrotation_wxyz = [1,0,0,0]\n");
  EXPECT_NE(id.find("tag[0].id"), std::string::npos) << id;
  const std::string dup =
      errorOf(tag + "rotation_wxyz = [1,0,0,0]\n" + tag + "rotation_wxyz = [1,0,0,0]\n");
  EXPECT_NE(dup.find("appears twice"), std::string::npos) << dup;
  const std::string typo = errorOf(tag + "rotation_wxyz = [1,0,0,0]\nsize_mm = 30\n");
  EXPECT_NE(typo.find("unknown key"), std::string::npos) << typo;
  const std::string small = errorOf("[cube]\nedge_m = 0.05\ntag_size_m = 0.06\n");
  EXPECT_NE(small.find("cube.tag_size_m"), std::string::npos) << small;
  EXPECT_NE(errorOf("[cube\n").find("not valid TOML"), std::string::npos);
}

TEST(TagLayoutFileTest, DeepNestingAndOddFilesAreRefused) {
  const std::string deep = errorOf("name = \"x\"\nposition_m = " + std::string(6000, '['));
  EXPECT_NE(deep.find("obj.toml:2: arrays and inline tables nested more than 32"),
            std::string::npos)
      << deep;
  std::string error;
  EXPECT_FALSE(loadTagLayout("/dev/zero", &error).has_value());
  EXPECT_NE(error.find("is a device"), std::string::npos) << error;
  EXPECT_FALSE(loadTagLayout("/tmp", &error).has_value());
  EXPECT_NE(error.find("is a directory"), std::string::npos) << error;
}

TEST(TagLayoutFileTest, MissingFileSaysSo) {
  std::string error;
  EXPECT_FALSE(loadTagLayout("/nonexistent/obj.toml", &error).has_value());
  EXPECT_NE(error.find("cannot open"), std::string::npos) << error;
}

}  // namespace
}  // namespace edgetrack
