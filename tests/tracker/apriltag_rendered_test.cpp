// SPDX-License-Identifier: Apache-2.0
// Tag corner refinement on frames from sim_source's renderer, with and without lens distortion.
#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "common/tag_layout.h"
#include "sim_source/renderer.h"
#include "sim_source/sensor_model.h"
#include "tracker/apriltag_family.h"
#include "tracker/apriltag_internal.h"
#include "tracker/apriltag_pose.h"
#include "tracker/distortion.h"

namespace edgetrack {
namespace {

constexpr double kDeg = std::numbers::pi / 180;
constexpr double kSizeM = 0.05;

struct CornerErrors {
  double outerRms = 0;  // refineTagCorners alone (the four outer edges)
  double gridRms = 0;   // then refineTagGrid (every edge of the cell grid)
  int tags = 0;
};

class AprilTagRenderedTest : public ::testing::TestWithParam<bool> {
 protected:
  void SetUp() override {
    camera_ = CameraModel::fromVerticalFov(1920, 1080, 60);
    if (GetParam()) camera_.distortion = {-0.12, 0.02, 0.0005, -0.0003, 0.0};
    std::string error;
    renderer_ = Renderer::create(camera_, &error);
    ASSERT_NE(renderer_, nullptr) << error;
    family_ = TagFamilyHandle::create(TagFamily::kTag36h11);
    ASSERT_NE(family_, nullptr);
    image_.create(camera_.height, camera_.width, CV_8UC1);
  }

  // A 50 mm tag at 1 m (47 px across), facing the camera, its centre at pixel (u, v).
  CornerErrors measure(const std::vector<std::array<double, 2>>& places) {
    CornerErrors e;
    double outer2 = 0, grid2 = 0;
    std::array<Eigen::Vector3d, 4> pts;
    for (int k = 0; k < 4; ++k) pts[static_cast<std::size_t>(k)] = tagCorner(k, kSizeM);
    for (const auto& [u, v] : places) {
      const Eigen::Vector2d ray = undistortFromPixelForTest(u, v);
      Pose pose;
      pose.orientation = orientationFromRollPitchYaw({0.1, 0, 0});
      pose.positionM = Eigen::Vector3d(ray.x(), ray.y(), 1.0);
      EXPECT_TRUE(renderTag(pose));
      std::array<Eigen::Vector2d, 4> truth;
      EXPECT_TRUE(projectTagCorners(camera_, pose, pts, truth));
      std::array<Eigen::Vector2d, 4> seed = truth;
      for (Eigen::Vector2d& c : seed) c += Eigen::Vector2d(0.3, -0.2);
      std::array<Eigen::Vector2d, 4> outer;
      if (!refineTagCorners(image_, *family_, seed, 4.0, outer)) {
        ADD_FAILURE() << "outer edges not refined at " << u << ", " << v;
        continue;
      }
      std::array<Eigen::Vector2d, 4> grid = outer;
      if (!refineTagGrid(image_, *family_, 0, camera_, grid)) {
        ADD_FAILURE() << "grid not refined at " << u << ", " << v;
        continue;
      }
      for (std::size_t k = 0; k < 4; ++k) {
        outer2 += (outer[k] - truth[k]).squaredNorm();
        grid2 += (grid[k] - truth[k]).squaredNorm();
      }
      ++e.tags;
    }
    if (e.tags > 0) {
      e.outerRms = std::sqrt(outer2 / (4 * e.tags));
      e.gridRms = std::sqrt(grid2 / (4 * e.tags));
    }
    return e;
  }

  // Renders the 50 mm tag36h11 tag 0 at `pose` into image_; false if the renderer failed.
  bool renderTag(const Pose& pose) {
    Scene scene;
    scene.count = 1;
    scene.targets[0].id = 1;
    scene.targets[0].kind = PatternKind::kAprilTag;
    scene.targets[0].tag = {TagFamily::kTag36h11, 0, kSizeM, 0.075};
    scene.targets[0].pose = pose;
    return renderer_->render(scene, PixelFormat::kGray8, image_.data, camera_.width) == 0;
  }

  Eigen::Vector2d undistortFromPixelForTest(double u, double v) const {
    return undistortFromPixel(camera_, {u, v});
  }

  CameraModel camera_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<TagFamilyHandle> family_;
  cv::Mat image_;
};

TEST_P(AprilTagRenderedTest, GridCornersAreExactAcrossTheFrame) {
  std::vector<std::array<double, 2>> places;
  for (double u : {80.0, 420.0, 780.5, 1140.25, 1500.0, 1840.0}) {
    for (double v : {80.0, 300.5, 540.25, 780.0, 1000.0}) places.push_back({u, v});
  }
  const CornerErrors e = measure(places);
  ASSERT_EQ(e.tags, static_cast<int>(places.size()));
  std::printf(
      "figures: %s, 50 mm at 1 m, %d places: corner RMS outer edges %.4f px, grid %.4f px\n",
      GetParam() ? "distorted" : "pinhole", e.tags, e.outerRms, e.gridRms);
  EXPECT_LT(e.gridRms, 0.02);
  EXPECT_LE(e.gridRms, e.outerRms * 1.25);
}

// A near tag is large (50 mm at 0.25 m: ~190 px), and at the frame's corners the lens bends its
// edges by tenths of a pixel: the outer edges must be fitted where they are straight, in the
// camera's undistorted image. Without the camera (pixels, as until 2026-12-12) the distorted
// case's corners are several times worse.
TEST_P(AprilTagRenderedTest, NearTagEdgesAreFittedWhereTheyAreStraight) {
  std::array<Eigen::Vector3d, 4> pts;
  for (int k = 0; k < 4; ++k) pts[static_cast<std::size_t>(k)] = tagCorner(k, kSizeM);
  double withCamera2 = 0, inPixels2 = 0;
  int n = 0;
  for (const auto& [u, v] : std::vector<std::array<double, 2>>{
           {190, 190}, {1730, 190}, {190, 890}, {1730, 890}, {960.5, 540.25}}) {
    const Eigen::Vector2d ray = undistortFromPixelForTest(u, v);
    Pose pose;
    pose.orientation = orientationFromRollPitchYaw({0.1, 0, 0});
    pose.positionM = 0.25 * Eigen::Vector3d(ray.x(), ray.y(), 1.0);
    ASSERT_TRUE(renderTag(pose));
    std::array<Eigen::Vector2d, 4> truth;
    ASSERT_TRUE(projectTagCorners(camera_, pose, pts, truth));
    std::array<Eigen::Vector2d, 4> seed = truth;
    for (Eigen::Vector2d& c : seed) c += Eigen::Vector2d(0.3, -0.2);
    std::array<Eigen::Vector2d, 4> straight, pixels;
    ASSERT_TRUE(refineTagCorners(image_, *family_, seed, 4.0, straight, &camera_)) << u << " " << v;
    ASSERT_TRUE(refineTagCorners(image_, *family_, seed, 4.0, pixels)) << u << " " << v;
    for (std::size_t k = 0; k < 4; ++k) {
      withCamera2 += (straight[k] - truth[k]).squaredNorm();
      inPixels2 += (pixels[k] - truth[k]).squaredNorm();
    }
    n += 4;
  }
  const double withCamera = std::sqrt(withCamera2 / n), inPixels = std::sqrt(inPixels2 / n);
  std::printf(
      "figures: %s, 50 mm at 0.25 m: corner RMS fitted undistorted %.4f px, in pixels %.4f px\n",
      GetParam() ? "distorted" : "pinhole", withCamera, inPixels);
  EXPECT_LT(withCamera, 0.02);
  if (GetParam()) {
    EXPECT_GT(inPixels, 3 * withCamera);
  }
}

// A single tag's pose covariance, from its four edge fits: under sensor noise the position error
// weighed by it must average ~3 (chi-square, 3 dof) with most errors inside its 95 % ellipsoid.
// Before, a single tag's covariance came from the pose fit's two residual degrees of freedom and
// ran to errors of ~100 sigma on near tags.
TEST_P(AprilTagRenderedTest, NearTagCovarianceIsHonestUnderSensorNoise) {
  std::array<Eigen::Vector3d, 4> pts;
  for (int k = 0; k < 4; ++k) pts[static_cast<std::size_t>(k)] = tagCorner(k, kSizeM);
  SensorEffects sensor;
  sensor.readNoiseSigma = 2.0;
  sensor.fullWellElectrons = 4000;
  sensor.defocusSigmaPx = 0.7;
  SensorModel model;
  AprilTagOptions options;
  double sum = 0;
  int inside = 0, n = 0;
  for (int k = 0; k < 30; ++k) {
    const Eigen::Vector2d ray = undistortFromPixelForTest(300 + 45.0 * k, 250 + 19.0 * k);
    Pose truth;
    truth.orientation = orientationFromRollPitchYaw({0.3 * k, 0.2 * std::sin(k), 0.25});
    truth.positionM = (0.25 + 0.005 * k) * Eigen::Vector3d(ray.x(), ray.y(), 1.0);
    ASSERT_TRUE(renderTag(truth));
    ASSERT_EQ(
        model.apply(sensor, 50 + k, image_.data, camera_.width, camera_.height, camera_.width), 0);
    std::array<Eigen::Vector2d, 4> truthCorners;
    ASSERT_TRUE(projectTagCorners(camera_, truth, pts, truthCorners));
    std::array<Eigen::Vector2d, 4> seed = truthCorners;
    for (Eigen::Vector2d& c : seed) c += Eigen::Vector2d(0.3, -0.2);
    std::array<Eigen::Vector2d, 4> corners;
    TagCornerCovariance cornerCovariance;
    ASSERT_TRUE(
        refineTagCorners(image_, *family_, seed, 4.0, corners, &camera_, &cornerCovariance));
    ASSERT_TRUE(cornerCovariance.valid);
    TargetObservation o;
    ASSERT_TRUE(solveSquarePose(camera_, corners, pts, kSizeM, options, nullptr, nullptr, o));
    std::array<double, 36> c{};
    ASSERT_TRUE(squarePoseCovariance(camera_, o.pose, pts, cornerCovariance.c, c));
    const Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> cov(c.data());
    const Eigen::Vector3d d = o.pose.positionM - truth.positionM;
    const double nees = d.dot(cov.topLeftCorner<3, 3>().ldlt().solve(d));
    sum += nees;
    inside += nees <= 7.8147 ? 1 : 0;
    ++n;
  }
  std::printf(
      "figures: %s, near tags under noise: position NEES mean %.2f (3 if honest), %d of %d "
      "inside the 95 %% ellipsoid\n",
      GetParam() ? "distorted" : "pinhole", sum / n, inside, n);
  EXPECT_GT(sum / n, 1.0);
  EXPECT_LT(sum / n, 6.0);
  EXPECT_GE(inside, 23);  // ~75 %
}

INSTANTIATE_TEST_SUITE_P(Lens, AprilTagRenderedTest, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return p.param ? std::string("Distorted") : std::string("Pinhole");
                         });

}  // namespace
}  // namespace edgetrack
