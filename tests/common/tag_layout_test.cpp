// SPDX-License-Identifier: Apache-2.0
// Tests of the tag families' facts and of tagged-object layouts (validation, the ready-made cube).
#include "common/tag_layout.h"

#include <set>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

TEST(TagLayoutTest, FamilyNamesReadBack) {
  for (TagFamily f : {TagFamily::kTag36h11, TagFamily::kTagStandard41h12, TagFamily::kTag25h9,
                      TagFamily::kTag16h5}) {
    const auto back = tagFamilyFromName(tagFamilyName(f));
    ASSERT_TRUE(back.has_value()) << tagFamilyName(f);
    EXPECT_EQ(*back, f);
    EXPECT_GT(tagFamilyIdCount(f), 0);
    EXPECT_GT(tagFamilyPrintedRatio(f), 1.0);
  }
  EXPECT_FALSE(tagFamilyFromName("tag36H11").has_value());
  EXPECT_DOUBLE_EQ(tagFamilyPrintedRatio(TagFamily::kTag36h11), 1.25);
  EXPECT_EQ(tagFamilyIdCount(TagFamily::kTag36h11), 587);
}

TEST(TagLayoutTest, CubeFacesAreOnTheCubeAndFaceOutwards) {
  const double edge = 0.05;
  const TagLayout dut_ = cubeLayout("cube", TagFamily::kTag36h11, edge, 0.04, 10);
  EXPECT_EQ(validateLayout(dut_), "");
  ASSERT_EQ(dut_.tags.size(), 6u);
  std::set<int> ids;
  for (const BundleTag& t : dut_.tags) {
    ids.insert(t.tagId);
    const Eigen::Matrix3d r = t.tagToObject.orientation.toRotationMatrix();
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
    // The printed face is seen from -z of the tag frame: -z must point out of the cube.
    const Eigen::Vector3d outward = -r.col(2);
    EXPECT_NEAR(outward.dot(t.tagToObject.positionM.normalized()), 1.0, 1e-12) << t.tagId;
    EXPECT_NEAR(t.tagToObject.positionM.norm(), edge / 2, 1e-12);
    // Every corner of the tag lies on the face: inside the cube's bounds, on its surface.
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        const Eigen::Vector3d c =
            t.tagToObject.isometry() * Eigen::Vector3d(sx * 0.02, sy * 0.02, 0);
        EXPECT_NEAR(c.cwiseAbs().maxCoeff(), edge / 2, 1e-12);
      }
    }
  }
  EXPECT_EQ(ids, (std::set<int>{10, 11, 12, 13, 14, 15}));
}

TEST(TagLayoutTest, ValidationNamesTheBadTag) {
  TagLayout base = cubeLayout("cube", TagFamily::kTag25h9, 0.05, 0.04, 0);
  TagLayout dup = base;
  dup.tags[3].tagId = dup.tags[1].tagId;
  EXPECT_NE(validateLayout(dup).find("tag[3]"), std::string::npos) << validateLayout(dup);
  TagLayout outOfFamily = base;
  outOfFamily.tags[2].tagId = 35;  // tag25h9 has ids 0..34
  EXPECT_NE(validateLayout(outOfFamily).find("not a tag25h9 id"), std::string::npos);
  TagLayout paper = base;
  paper.tags[0].paperM = 0.01;
  EXPECT_NE(validateLayout(paper).find("paper"), std::string::npos);
  TagLayout quat = base;
  quat.tags[5].tagToObject.orientation.coeffs() *= 2.0;
  EXPECT_NE(validateLayout(quat).find("unit quaternion"), std::string::npos);
  TagLayout empty = base;
  empty.tags.clear();
  EXPECT_NE(validateLayout(empty), "");
}

}  // namespace
}  // namespace edgetrack
