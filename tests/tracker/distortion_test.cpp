// SPDX-License-Identifier: Apache-2.0
// Tests that the allocation-free lens model agrees with OpenCV's.
#include "tracker/distortion.h"

#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

namespace edgetrack {
namespace {

CameraModel distortedCamera() {
  CameraModel c = CameraModel::fromVerticalFov(1920, 1080, 60);
  c.fx = 940.5;
  c.cx = 962.25;
  c.cy = 537.75;
  c.distortion = {-0.25, 0.08, 0.001, -0.0015, -0.01};
  return c;
}

std::vector<cv::Point3d> sampleRays() {
  std::vector<cv::Point3d> rays;
  for (double y = -0.5; y <= 0.5; y += 0.125) {
    for (double x = -0.9; x <= 0.9; x += 0.15) rays.emplace_back(x, y, 1.0);
  }
  return rays;
}

TEST(DistortionTest, ProjectionMatchesOpenCv) {
  const CameraModel c = distortedCamera();
  const cv::Matx33d k(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const cv::Mat d(1, 5, CV_64F, const_cast<double*>(c.distortion.data()));
  const auto rays = sampleRays();
  std::vector<cv::Point2d> expected;
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, d, expected);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Vector2d dut_ = distortToPixel(c, {rays[i].x, rays[i].y});
    EXPECT_NEAR(dut_.x(), expected[i].x, 1e-9) << i;
    EXPECT_NEAR(dut_.y(), expected[i].y, 1e-9) << i;
  }
}

TEST(DistortionTest, UndistortionInvertsTheProjection) {
  const CameraModel c = distortedCamera();
  for (const cv::Point3d& r : sampleRays()) {
    const Eigen::Vector2d pixel = distortToPixel(c, {r.x, r.y});
    const Eigen::Vector2d dut_ = undistortFromPixel(c, pixel);
    EXPECT_NEAR(dut_.x(), r.x, 1e-9);
    EXPECT_NEAR(dut_.y(), r.y, 1e-9);
  }
}

TEST(DistortionTest, WithoutDistortionIsThePinhole) {
  const CameraModel c = CameraModel::fromVerticalFov(640, 480, 60);
  const Eigen::Vector2d p = distortToPixel(c, {0.1, -0.2});
  EXPECT_DOUBLE_EQ(p.x(), c.fx * 0.1 + c.cx);
  EXPECT_DOUBLE_EQ(p.y(), c.fy * -0.2 + c.cy);
  const Eigen::Vector2d n = undistortFromPixel(c, p);
  EXPECT_NEAR(n.x(), 0.1, 1e-15);
  EXPECT_NEAR(n.y(), -0.2, 1e-15);
}

TEST(DistortionTest, PinholeAndLensPixelsAreTheSameRay) {
  const CameraModel c = distortedCamera();
  for (const cv::Point3d& r : sampleRays()) {
    const Eigen::Vector2d lens = distortToPixel(c, {r.x, r.y});
    const Eigen::Vector2d pinhole = pinholePixel(c, lens);
    EXPECT_NEAR(pinhole.x(), c.fx * r.x + c.cx, 1e-6);
    EXPECT_NEAR(pinhole.y(), c.fy * r.y + c.cy, 1e-6);
    const Eigen::Vector2d back = lensPixel(c, pinhole);
    EXPECT_NEAR(back.x(), lens.x(), 1e-6);
    EXPECT_NEAR(back.y(), lens.y(), 1e-6);
  }
  const CameraModel plain = CameraModel::fromVerticalFov(640, 480, 60);
  EXPECT_EQ(pinholePixel(plain, {12.5, 40.25}), Eigen::Vector2d(12.5, 40.25));
  EXPECT_EQ(lensPixel(plain, {12.5, 40.25}), Eigen::Vector2d(12.5, 40.25));
}

}  // namespace
}  // namespace edgetrack
