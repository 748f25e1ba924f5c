// SPDX-License-Identifier: Apache-2.0
// Tests of the grid-line corner refiner on frames from the synthetic camera.
#include "tracker/grid_refiner.h"

#include <limits>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "sim_source/renderer.h"

namespace edgetrack {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kNx = 9;
constexpr int kNy = 6;

class GridRefinerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    camera_ = CameraModel::fromVerticalFov(1920, 1080, 60);
    std::string error;
    renderer_ = Renderer::create(camera_, &error);
    ASSERT_NE(renderer_, nullptr) << error;
    image_.create(camera_.height, camera_.width, CV_8UC1);
  }

  // Renders the default board with its centre at `distanceM` and returns the true inner corners.
  std::vector<cv::Point2f> render(double distanceM, const RollPitchYaw& angles,
                                  const Eigen::Vector2d& centreM = {0.004, -0.003}) {
    Scene scene;
    scene.count = 1;
    scene.targets[0].id = 1;
    Pose pose;
    pose.orientation = orientationFromRollPitchYaw(angles);
    pose.positionM = Eigen::Vector3d(centreM.x(), centreM.y(), distanceM) -
                     pose.orientation * checkerboardCentreM(scene.targets[0].board);
    scene.targets[0].pose = pose;
    EXPECT_EQ(renderer_->render(scene, PixelFormat::kGray8, image_.data, camera_.width), 0);
    std::vector<cv::Point2f> truth;
    for (int j = 0; j < kNy; ++j) {
      for (int i = 0; i < kNx; ++i) {
        const Eigen::Vector3d c = pose.isometry() * Eigen::Vector3d(i * 0.005, j * 0.005, 0);
        truth.emplace_back(static_cast<float>(camera_.fx * c.x() / c.z() + camera_.cx),
                           static_cast<float>(camera_.fy * c.y() / c.z() + camera_.cy));
      }
    }
    return truth;
  }

  static std::vector<cv::Point2f> perturbed(const std::vector<cv::Point2f>& in, double sigmaPx) {
    std::mt19937 rng(7);
    std::normal_distribution<float> noise(0.0f, static_cast<float>(sigmaPx));
    std::vector<cv::Point2f> out = in;
    for (cv::Point2f& p : out) p += cv::Point2f(noise(rng), noise(rng));
    return out;
  }

  static double rmsError(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
    double s = 0;
    for (std::size_t k = 0; k < a.size(); ++k) s += std::pow(cv::norm(a[k] - b[k]), 2);
    return std::sqrt(s / a.size());
  }

  CameraModel camera_;
  std::unique_ptr<Renderer> renderer_;
  cv::Mat image_;
  GridRefiner dut_{kNx, kNy};
};

TEST_F(GridRefinerTest, RecoversCornersFromNoisyStartFacingTheCamera) {
  const auto truth = render(0.3, {0, 0, 0});
  auto corners = perturbed(truth, 0.1);
  GridRefinerReport report;
  ASSERT_TRUE(dut_.refine(image_, camera_, corners, &report));
  EXPECT_EQ(report.linesFitted, kNx + kNy);
  EXPECT_LT(rmsError(corners, truth), 0.01) << "start " << rmsError(perturbed(truth, 0.1), truth);
}

TEST_F(GridRefinerTest, RecoversCornersOfATiltedRolledBoard) {
  for (const RollPitchYaw& a :
       {RollPitchYaw{150 * kDeg, 25 * kDeg, -20 * kDeg},
        RollPitchYaw{-70 * kDeg, -28 * kDeg, 10 * kDeg}, RollPitchYaw{45 * kDeg, 0, 55 * kDeg}}) {
    const auto truth = render(0.3, a);
    auto corners = perturbed(truth, 0.1);
    ASSERT_TRUE(dut_.refine(image_, camera_, corners)) << a.rollRad << " " << a.pitchRad;
    EXPECT_LT(rmsError(corners, truth), 0.01);
  }
}

TEST_F(GridRefinerTest, RefinesAShearedBoardSeenSteeplyFromTheSide) {
  // Pitched 70 degrees near the frame's left edge: the grid lines cross at ~25 degrees and are
  // 5.5 px apart across sides of 14-16 px. Bands sized by the sides reached the next line, and
  // profiles near a corner read the crossing edge: the refiner gave up on every line. Profiles
  // along the crossing lines keep clear of them along nearly all of each segment.
  const auto truth = render(0.3, {0, -70 * kDeg, 0}, {-0.254, 0});
  const double spacing = gridLineSpacing(truth, kNx, kNy);
  EXPECT_GT(spacing, 4.5);
  EXPECT_LT(spacing, 6.5);
  auto corners = perturbed(truth, 0.1);
  GridRefinerReport report;
  ASSERT_TRUE(dut_.refine(image_, camera_, corners, &report));
  EXPECT_EQ(report.linesFitted, kNx + kNy);
  std::printf("[  figures ] sheared board: corner RMS %.4f px from %.4f px\n",
              rmsError(corners, truth), rmsError(perturbed(truth, 0.1), truth));
  EXPECT_LT(rmsError(corners, truth), 0.02);  // profiles along the normal: 0.058 px
}

TEST_F(GridRefinerTest, RefinesSquaresOfFourPixels) {
  // 1.0 m and turned 30 degrees: squares of 4.7 by ~4 px, whose segments between the margins
  // are under 2 px long. Sampling them from the first whole pixel past the margin left one
  // profile on some where two fit, and the lines failed their sample count.
  for (const RollPitchYaw& a :
       {RollPitchYaw{0, 0, 30 * kDeg}, RollPitchYaw{10 * kDeg, 30 * kDeg, 0},
        RollPitchYaw{-20 * kDeg, 20 * kDeg, 20 * kDeg}}) {
    const auto truth = render(1.0, a);
    cv::GaussianBlur(image_, image_, cv::Size(), 0.7, 0.7, cv::BORDER_REPLICATE);
    auto corners = perturbed(truth, 0.1);
    ASSERT_TRUE(dut_.refine(image_, camera_, corners)) << a.rollRad << " " << a.pitchRad;
    EXPECT_LT(rmsError(corners, truth), 0.03);
  }
}

TEST(GridLineSpacingTest, IsTheSideUnshearedAndTheThicknessSheared) {
  // A 3 x 2 grid of 10 px squares; then the same sheared so that rows step (10, 0) and columns
  // (8, 6): the rows are 6 px apart, the columns 60 / 10 = 6 px too.
  std::vector<cv::Point2f> square, sheared;
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 3; ++i) {
      square.emplace_back(10.0f * i, 10.0f * j);
      sheared.emplace_back(10.0f * i + 8.0f * j, 6.0f * j);
    }
  }
  EXPECT_NEAR(gridLineSpacing(square, 3, 2), 10.0, 1e-9);
  EXPECT_NEAR(gridLineSpacing(sheared, 3, 2), 6.0, 1e-6);
  EXPECT_EQ(gridLineSpacing(sheared, 2, 2), 0.0);  // wrong size
}

TEST_F(GridRefinerTest, WorksOnSmallSquaresFarAway) {
  // 5 mm squares at 0.75 m are about 6 px across.
  const auto truth = render(0.75, {10 * kDeg, 10 * kDeg, 0});
  auto corners = perturbed(truth, 0.1);
  ASSERT_TRUE(dut_.refine(image_, camera_, corners));
  EXPECT_LT(rmsError(corners, truth), 0.02);
}

// The reason the refiner exists: on the same frames it must beat OpenCV's cornerSubPix (the
// prototype's refinement) by an order of magnitude.
TEST_F(GridRefinerTest, BeatsCornerSubPixTenfold) {
  double subPixSum = 0, gridSum = 0;
  int frames = 0;
  for (int k = 0; k < 8; ++k) {
    const RollPitchYaw a{20 * std::sin(k) * kDeg, 25 * std::cos(1.3 * k) * kDeg,
                         25 * std::sin(0.7 * k) * kDeg};
    const auto truth = render(0.3, a);
    auto subPix = perturbed(truth, 0.3);
    cv::cornerSubPix(image_, subPix, cv::Size(6, 6), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
    auto grid = subPix;
    ASSERT_TRUE(dut_.refine(image_, camera_, grid)) << k;
    subPixSum += rmsError(subPix, truth);
    gridSum += rmsError(grid, truth);
    ++frames;
  }
  std::printf(
      "[  figures ] corner RMS error at 0.3 m over %d frames: cornerSubPix %.4f px, "
      "grid lines %.4f px\n",
      frames, subPixSum / frames, gridSum / frames);
  EXPECT_LT(gridSum, subPixSum / 10);
}

// A defocused lens blurs each edge symmetrically, so the edge (and the corner) stays where it
// was; the refiner must not move it. The band across an edge is a few pixels wide on small
// squares, so a blurred edge has not levelled off at the band's ends: read there, the two levels
// are biased unequally whenever the band is off-centre from the edge. The refiner re-centres each
// profile on the edge and makes the band 0.4 of a square; a fixed band of whole pixels, 0.3 of a
// square, left 0.0006 / 0.0052 / 0.0126 px at sigma 0 / 0.7 / 1.0 here.
TEST_F(GridRefinerTest, DefocusBlurDoesNotMoveTheCorners) {
  struct View {
    double distanceM;
    RollPitchYaw angles;
  };
  const View views[] = {
      {0.3, {20 * kDeg, 25 * kDeg, 30 * kDeg}}, {0.5, {3 * kDeg, -4 * kDeg, 2 * kDeg}},
      {0.6, {-5 * kDeg, 10 * kDeg, -3 * kDeg}}, {0.6, {10 * kDeg, 15 * kDeg, 25 * kDeg}},
      {0.7, {5 * kDeg, 5 * kDeg, 4 * kDeg}},    {0.75, {-8 * kDeg, 3 * kDeg, -6 * kDeg}}};
  const double sigmas[] = {0.0, 0.7, 1.0};
  double rms[3] = {};
  cv::Mat blurred, level;
  for (int k = 0; k < 3; ++k) {
    double sum = 0;
    for (const View& v : views) {
      const auto truth = render(v.distanceM, v.angles);
      if (sigmas[k] > 0) {
        // In float, as the synthetic camera's sensor model does: OpenCV then sizes the kernel to
        // +-4 sigma (on 8-bit images +-3 sigma, which cuts sigma 0.7 at +-2 px).
        image_.convertTo(level, CV_32F);
        cv::GaussianBlur(level, level, cv::Size(), sigmas[k], sigmas[k], cv::BORDER_REPLICATE);
        level.convertTo(blurred, CV_8U);
      } else {
        image_.copyTo(blurred);
      }
      auto corners = perturbed(truth, 0.1);
      ASSERT_TRUE(dut_.refine(blurred, camera_, corners)) << v.distanceM << " sigma " << sigmas[k];
      sum += std::pow(rmsError(corners, truth), 2);
    }
    rms[k] = std::sqrt(sum / std::size(views));
  }
  std::printf(
      "[  figures ] corner RMS error over %zu views at 0.3-0.75 m, defocus sigma 0 / 0.7 / 1.0 px: "
      "%.4f / %.4f / %.4f px\n",
      std::size(views), rms[0], rms[1], rms[2]);
  // Measured: 0.0011 / 0.0035 / 0.0052 px. The bounds under blur fail the fixed band's figures.
  EXPECT_LT(rms[0], 0.002);
  EXPECT_LT(rms[1], 0.005);
  EXPECT_LT(rms[2], 0.008);
}

// Squares of ~20 px get the centroid by default (centredBelowPx 12); centred profiles there
// read the edges better under blur and noise, at about 20 times the cost (bench/tracker_bench).
TEST_F(GridRefinerTest, CentredProfilesOnNearBoardsReadNoisyEdgesBetter) {
  GridRefinerOptions everywhere;
  everywhere.centredBelowPx = std::numeric_limits<double>::infinity();
  GridRefiner profiles(kNx, kNy, everywhere);
  const auto truth = render(0.25, {4 * kDeg, -6 * kDeg, 8 * kDeg});
  cv::Mat level, noisy;
  image_.convertTo(level, CV_32F, 0.8, 20);
  cv::GaussianBlur(level, level, cv::Size(), 0.9, 0.9, cv::BORDER_REPLICATE);
  cv::Mat noise(level.size(), CV_32F);
  cv::RNG rng(11);
  double sum[2] = {};
  constexpr int kDraws = 16;
  for (int d = 0; d < kDraws; ++d) {
    rng.fill(noise, cv::RNG::NORMAL, 0, 3.0);
    cv::Mat(level + noise).convertTo(noisy, CV_8U);
    auto centroid = perturbed(truth, 0.1);
    auto profiled = centroid;
    ASSERT_TRUE(dut_.refine(noisy, camera_, centroid)) << d;
    ASSERT_TRUE(profiles.refine(noisy, camera_, profiled)) << d;
    sum[0] += std::pow(rmsError(centroid, truth), 2);
    sum[1] += std::pow(rmsError(profiled, truth), 2);
  }
  const double centroidRms = std::sqrt(sum[0] / kDraws);
  const double profileRms = std::sqrt(sum[1] / kDraws);
  std::printf(
      "[  figures ] corner RMS at 0.25 m, blur 0.9 px, noise 3 levels, %d draws: "
      "centroid %.4f px, centred profiles %.4f px\n",
      kDraws, centroidRms, profileRms);
  EXPECT_LT(profileRms, 0.9 * centroidRms);
}

TEST_F(GridRefinerTest, LeavesCornersAloneWhenTheyAreNotOnTheBoard) {
  render(0.3, {0, 0, 0});
  std::vector<cv::Point2f> corners;
  for (int j = 0; j < kNy; ++j) {
    for (int i = 0; i < kNx; ++i) corners.emplace_back(100.0f + 15 * i, 100.0f + 15 * j);
  }
  const auto before = corners;
  EXPECT_FALSE(dut_.refine(image_, camera_, corners));
  EXPECT_EQ(corners, before);
}

TEST_F(GridRefinerTest, RefusesSquaresTooSmallToMeasure) {
  const auto truth = render(1.6, {0, 0, 0});  // under 3 px per square
  auto corners = truth;
  EXPECT_FALSE(dut_.refine(image_, camera_, corners));
  EXPECT_EQ(corners, truth);
}

TEST_F(GridRefinerTest, RefusesWrongSizedInput) {
  render(0.3, {0, 0, 0});
  std::vector<cv::Point2f> corners(10);
  EXPECT_FALSE(dut_.refine(image_, camera_, corners));
  cv::Mat rgb(image_.rows, image_.cols, CV_8UC3);
  auto truth = render(0.3, {0, 0, 0});
  EXPECT_FALSE(dut_.refine(rgb, camera_, truth));
}

}  // namespace
}  // namespace edgetrack
