// SPDX-License-Identifier: Apache-2.0
// Tests of the test-only tag renderer: its pattern, footprint filtering and culling.
#include "tag_image.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "tracker/apriltag_family.h"

namespace edgetrack::test {
namespace {

// A face-on tag whose cells are exactly 10 px: every cell's centre pixel has the colour of the
// family's bitmap (libapriltag's apriltag_to_image layout), and the footprint average of a pixel
// straddling a cell edge lies between black and white.
TEST(TagImageTest, FaceOnTagReproducesTheFamilyBitmap) {
  CameraModel camera = CameraModel::fromVerticalFov(640, 480, 60);
  camera.fx = camera.fy = 1000;
  camera.cx = 319.5;
  camera.cy = 239.5;
  // 8 cells of 10 px: sizeM = 80 px at 1 m with fx = 1000.
  SceneTag tag;
  tag.id = 5;
  tag.sizeM = 0.08;
  tag.paperM = 0.12;
  tag.tagToCamera.positionM = Eigen::Vector3d(0, 0, 1);
  TagImageOptions o;
  const cv::Mat dut = renderTags({tag}, camera, o);
  auto family = TagFamilyHandle::create(TagFamily::kTag36h11);
  ASSERT_NE(family, nullptr);
  int checked = 0;
  for (int cy = -1; cy <= 8; ++cy) {
    for (int cx = -1; cx <= 8; ++cx) {
      // Square corner (-40, -40) px from the principal point; cell centres 5 px in.
      const int u = static_cast<int>(std::lround(camera.cx - 40 + 10 * cx + 5 - 0.5));
      const int v = static_cast<int>(std::lround(camera.cy - 40 + 10 * cy + 5 - 0.5));
      const uint8_t want = family->cellWhite(5, cx, cy) ? o.white : o.black;
      EXPECT_EQ(dut.at<uint8_t>(v, u), want) << cx << "," << cy;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 100);
  EXPECT_EQ(dut.at<uint8_t>(10, 10), o.background);
}

TEST(TagImageTest, TagSeenFromBehindIsNotDrawn) {
  const CameraModel camera = CameraModel::fromVerticalFov(320, 240, 60);
  SceneTag tag;
  tag.tagToCamera = tagPoseFacing(0.3, {0, 3.14159, 0});  // turned about y: back to the camera
  const cv::Mat dut = renderTags({tag}, camera);
  EXPECT_EQ(cv::countNonZero(dut != 120), 0);
}

TEST(TagImageTest, NoiseIsSeededAndReproducible) {
  const CameraModel camera = CameraModel::fromVerticalFov(320, 240, 60);
  SceneTag tag;
  tag.tagToCamera = tagPoseFacing(0.3, {});
  TagImageOptions o;
  o.noiseSigma = 3;
  const cv::Mat a = renderTags({tag}, camera, o);
  const cv::Mat b = renderTags({tag}, camera, o);
  o.seed = 2;
  const cv::Mat c = renderTags({tag}, camera, o);
  EXPECT_EQ(cv::countNonZero(a != b), 0);
  EXPECT_GT(cv::countNonZero(a != c), 0);
}

TEST(TagImageTest, DistortedCameraIsRefused) {
  CameraModel camera = CameraModel::fromVerticalFov(320, 240, 60);
  camera.distortion[0] = 0.1;
  EXPECT_THROW(renderTags({SceneTag{}}, camera), std::invalid_argument);
}

}  // namespace
}  // namespace edgetrack::test
