// SPDX-License-Identifier: Apache-2.0
// Tests of the fixed-size pose refinement: it agrees with OpenCV's solver and survives 180 degrees.
#include "tracker/pose_solver.h"

#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

namespace edgetrack {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kF = 935.3;

struct Problem {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> observed;  // normalised
  Pose truth;
};

Problem makeProblem(const RollPitchYaw& angles, double noisePx, unsigned seed) {
  Problem p;
  p.truth.orientation = orientationFromRollPitchYaw(angles);
  p.truth.positionM = Eigen::Vector3d(0.01, -0.005, 0.3);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, noisePx / kF);
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 9; ++i) {
      p.points.emplace_back(i * 0.005, j * 0.005, 0);
      const Eigen::Vector3d c = p.truth.isometry() * p.points.back();
      p.observed.emplace_back(c.x() / c.z() + noise(rng), c.y() / c.z() + noise(rng));
    }
  }
  return p;
}

Pose perturbed(const Pose& pose) {
  Pose out = pose;
  out.orientation = pose.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(
                                           4 * kDeg, Eigen::Vector3d(1, 2, 0.5).normalized()));
  out.positionM += Eigen::Vector3d(0.003, -0.002, 0.01);
  return out;
}

TEST(PoseSolverTest, ConvergesToTheTruthWithoutNoise) {
  for (double roll : {0.0, 90.0, 179.0, 180.0, -135.0}) {
    const Problem p = makeProblem({roll * kDeg, 25 * kDeg, -10 * kDeg}, 0, 1);
    Pose dut_ = perturbed(p.truth);
    PoseSolverResult r;
    ASSERT_TRUE(refinePose(p.points.data(), p.observed.data(), p.points.size(), kF, kF, dut_, &r));
    EXPECT_TRUE(r.converged) << roll;
    EXPECT_LT((dut_.positionM - p.truth.positionM).norm(), 1e-9) << roll;
    EXPECT_LT(rotationAngleBetween(dut_.orientation, p.truth.orientation), 1e-9) << roll;
  }
}

TEST(PoseSolverTest, AgreesWithOpenCvOnNoisyCorners) {
  const Problem p = makeProblem({30 * kDeg, 20 * kDeg, 15 * kDeg}, 0.2, 7);
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (std::size_t k = 0; k < p.points.size(); ++k) {
    object.emplace_back(p.points[k].x(), p.points[k].y(), 0);
    image.emplace_back(kF * p.observed[k].x() + 960, kF * p.observed[k].y() + 540);
  }
  const cv::Matx33d k(kF, 0, 960, 0, kF, 540, 0, 0, 1);
  double rv[3], tv[3];
  const Pose start = perturbed(p.truth);
  start.toRvecTvec(rv, tv);
  cv::Mat rvec(3, 1, CV_64F, rv), tvec(3, 1, CV_64F, tv);
  cv::solvePnP(object, image, k, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  const Pose opencv = Pose::fromRvecTvec(rv, tv);
  Pose dut_ = start;
  ASSERT_TRUE(
      refinePose(p.points.data(), p.observed.data(), p.points.size(), kF, kF, dut_, nullptr));
  EXPECT_LT((dut_.positionM - opencv.positionM).norm(), 1e-8);
  EXPECT_LT(rotationAngleBetween(dut_.orientation, opencv.orientation), 1e-7);
}

TEST(PoseSolverTest, CovarianceMatchesTheScatterOfRepeatedSolves) {
  // With 0.1 px of noise, the reported sigma of z should match the spread over many draws.
  std::vector<double> z;
  double reportedVar = 0;
  for (unsigned seed = 0; seed < 200; ++seed) {
    const Problem p = makeProblem({10 * kDeg, 20 * kDeg, 0}, 0.1, seed);
    Pose dut_ = perturbed(p.truth);
    PoseSolverResult r;
    ASSERT_TRUE(refinePose(p.points.data(), p.observed.data(), p.points.size(), kF, kF, dut_, &r));
    ASSERT_TRUE(r.covarianceValid);
    z.push_back(dut_.positionM.z());
    reportedVar += r.covariance[2 * 6 + 2];
  }
  double mean = 0;
  for (double v : z) mean += v;
  mean /= z.size();
  double var = 0;
  for (double v : z) var += (v - mean) * (v - mean);
  var /= z.size() - 1;
  reportedVar /= z.size();
  EXPECT_GT(reportedVar / var, 0.7);
  EXPECT_LT(reportedVar / var, 1.4);
}

TEST(PoseSolverTest, RefusesTooFewPointsOrPointsBehindTheCamera) {
  const Problem p = makeProblem({0, 0, 0}, 0, 1);
  Pose dut_ = p.truth;
  EXPECT_FALSE(refinePose(p.points.data(), p.observed.data(), 3, kF, kF, dut_, nullptr));
  dut_.positionM.z() = -0.3;
  EXPECT_FALSE(
      refinePose(p.points.data(), p.observed.data(), p.points.size(), kF, kF, dut_, nullptr));
  EXPECT_DOUBLE_EQ(dut_.positionM.z(), -0.3);  // untouched
}

}  // namespace
}  // namespace edgetrack
