// SPDX-License-Identifier: Apache-2.0
// Tests of calibration/reference_extrinsics.h: averaging, refusals, covariance, and rendered views.
#include "calibration/reference_extrinsics.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "board_views.h"
#include "tracker/checkerboard_tracker.h"
#include "tracker/observation.h"

namespace edgetrack {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180;

Pose makePose(const Eigen::Vector3d& t, double angleRad, const Eigen::Vector3d& axis) {
  Pose p;
  p.positionM = t;
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(angleRad, axis.normalized()));
  return p;
}

PoseSample sampleOf(const Pose& p, const std::string& name) {
  PoseSample s;
  s.name = name;
  s.cameraFromTarget = p;
  s.flags = obsflags::kFound;
  return s;
}

TEST(AveragePosesTest, MeanOfSymmetricPerturbationsIsTheCentre) {
  const Pose centre = makePose({0.1, -0.2, 1.0}, 0.8, {1, 2, 3});
  std::vector<Pose> poses;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      Pose p = centre;
      const Eigen::Vector3d v = sign * 0.01 * Eigen::Vector3d::Unit(axis);
      p.orientation = quaternionFromRotationVector(v) * centre.orientation;
      // Flip half of the quaternions' signs: the same rotations.
      if (sign < 0) p.orientation.coeffs() = -p.orientation.coeffs();
      p.positionM += 0.002 * sign * Eigen::Vector3d::Unit(axis);
      poses.push_back(p);
    }
  }
  const PoseAverage a = averagePoses(poses);
  EXPECT_LT(rotationAngleBetween(a.mean.orientation, centre.orientation), 1e-12);
  EXPECT_LT((a.mean.positionM - centre.positionM).norm(), 1e-15);
  // Each pose 0.01 rad and 2 mm from the centre: spread sqrt(6 * 0.01^2 / 5).
  EXPECT_NEAR(a.angleSpreadRad, std::sqrt(6 * 1e-4 / 5), 1e-9);
  EXPECT_NEAR(a.positionSpreadM, std::sqrt(6 * 4e-6 / 5), 1e-12);
  EXPECT_NEAR(a.maxAngleDeviationRad, 0.01, 1e-9);
  EXPECT_NEAR(a.sampleCovariance(3, 3), 2 * 1e-4 / 5, 1e-9);
}

TEST(AveragePosesTest, KarcherMeanOfTwoRotationsIsHalfway) {
  const Pose a = makePose({0, 0, 0}, 0.0, {0, 0, 1});
  const Pose b = makePose({0, 0, 0}, 1.2, {0, 0, 1});
  const PoseAverage avg = averagePoses({a, b});
  EXPECT_NEAR(rotationAngleBetween(avg.mean.orientation, a.orientation), 0.6, 1e-12);
  EXPECT_NEAR(rotationAngleBetween(avg.mean.orientation, b.orientation), 0.6, 1e-12);
}

TEST(ReferenceExtrinsicsTest, ComposesWithTheTargetsWorldPose) {
  const Pose worldFromTarget = makePose({0.5, 0.2, 0.0}, 0.4, {0, 0, 1});
  const Pose worldFromCamera = makePose({0.3, -0.6, 0.9}, 2.5, {1, 0.2, 0.1});
  const Pose cameraFromTarget =
      Pose::fromIsometry(worldFromCamera.isometry().inverse() * worldFromTarget.isometry());
  std::vector<PoseSample> samples(12, sampleOf(cameraFromTarget, "f"));
  std::string error;
  const auto r = estimateReferenceExtrinsics(worldFromTarget, Matrix6d::Zero(), samples,
                                             ReferenceOptions{}, &error);
  ASSERT_TRUE(r) << error;
  EXPECT_LT((r->worldFromCamera.pose.positionM - worldFromCamera.positionM).norm(), 1e-12);
  EXPECT_LT(rotationAngleBetween(r->worldFromCamera.pose.orientation, worldFromCamera.orientation),
            1e-12);
}

TEST(ReferenceExtrinsicsTest, RefusesTooFewFrames) {
  std::vector<PoseSample> samples(5, sampleOf(makePose({0, 0, 1}, 0.3, {1, 0, 0}), "f"));
  ReferenceOptions o;
  o.minFrames = 6;
  std::string error;
  EXPECT_FALSE(estimateReferenceExtrinsics(Pose{}, Matrix6d::Zero(), samples, o, &error));
  EXPECT_NE(error.find("only 5 frames"), std::string::npos) << error;
  samples.push_back(samples.front());
  EXPECT_TRUE(estimateReferenceExtrinsics(Pose{}, Matrix6d::Zero(), samples, o, &error));
}

TEST(ReferenceExtrinsicsTest, RefusesAnAmbiguousPoseNamingTheFrame) {
  std::vector<PoseSample> samples(20, sampleOf(makePose({0, 0, 1}, 0.3, {1, 0, 0}), "f"));
  samples[7].name = "frame_007.png";
  samples[7].flags |= obsflags::kAmbiguous;
  std::string error;
  EXPECT_FALSE(
      estimateReferenceExtrinsics(Pose{}, Matrix6d::Zero(), samples, ReferenceOptions{}, &error));
  EXPECT_NE(error.find("frame_007.png: the pose is ambiguous"), std::string::npos) << error;
}

TEST(ReferenceExtrinsicsTest, RefusesATargetThatMoved) {
  const Pose base = makePose({0, 0, 1}, 0.3, {1, 0, 0});
  std::string error;
  // A jump of 1.5 mm halfway: spread 0.75 mm, under the 1 mm; the halves 1.5 mm apart.
  std::vector<PoseSample> jump;
  for (int i = 0; i < 20; ++i) {
    Pose p = base;
    if (i >= 10) p.positionM.x() += 1.5e-3;
    jump.push_back(sampleOf(p, "f"));
  }
  EXPECT_FALSE(
      estimateReferenceExtrinsics(Pose{}, Matrix6d::Zero(), jump, ReferenceOptions{}, &error));
  EXPECT_NE(error.find("first half"), std::string::npos) << error;
  // Rotation scattered by +-0.15 degree: spread above 0.1 degree.
  std::vector<PoseSample> shaking;
  for (int i = 0; i < 20; ++i) {
    Pose p = base;
    p.orientation =
        quaternionFromRotationVector(Eigen::Vector3d(0, (i % 2 ? 0.15 : -0.15) * kDeg, 0)) *
        p.orientation;
    shaking.push_back(sampleOf(p, "f"));
  }
  EXPECT_FALSE(
      estimateReferenceExtrinsics(Pose{}, Matrix6d::Zero(), shaking, ReferenceOptions{}, &error));
  EXPECT_NE(error.find("the target moved"), std::string::npos) << error;
  ReferenceOptions loose;
  loose.maxSpreadRad = 0.2 * kDeg;
  EXPECT_TRUE(estimateReferenceExtrinsics(Pose{}, Matrix6d::Zero(), shaking, loose, &error))
      << error;
}

// The first-order covariance against Monte Carlo: measurement and target errors drawn from their
// covariances, the composed poses' scatter measured in the world convention.
TEST(ReferenceExtrinsicsTest, CovarianceMatchesMonteCarlo) {
  const Pose worldFromTarget = makePose({0.5, 0.2, 0.1}, 0.9, {0, 1, 1});
  const Pose cameraFromTarget = makePose({0.1, -0.05, 1.2}, 2.0, {1, 0.3, 0.2});
  Matrix6d a = Matrix6d::Random();
  const Matrix6d cm = 1e-7 * a * a.transpose();
  a = Matrix6d::Random();
  const Matrix6d ct = 1e-7 * a * a.transpose();
  const PoseWithCovariance nominal = worldFromCameraOf(worldFromTarget, ct, cameraFromTarget, cm);
  const Matrix6d lm = cm.llt().matrixL();
  const Matrix6d lt = ct.llt().matrixL();
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  Matrix6d empirical = Matrix6d::Zero();
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix<double, 6, 1> zm, zt;
    for (int k = 0; k < 6; ++k) zm[k] = n01(rng), zt[k] = n01(rng);
    const Eigen::Matrix<double, 6, 1> em = lm * zm, et = lt * zt;
    Pose m = cameraFromTarget, t = worldFromTarget;
    m.positionM += em.head<3>();
    m.orientation = quaternionFromRotationVector(em.tail<3>()) * m.orientation;
    t.positionM += et.head<3>();
    t.orientation = quaternionFromRotationVector(et.tail<3>()) * t.orientation;
    const PoseWithCovariance w = worldFromCameraOf(t, Matrix6d::Zero(), m, Matrix6d::Zero());
    Eigen::Matrix<double, 6, 1> d;
    d.head<3>() = w.pose.positionM - nominal.pose.positionM;
    d.tail<3>() = rotationVector(w.pose.orientation * nominal.pose.orientation.conjugate());
    empirical += d * d.transpose() / n;
  }
  const double scale = nominal.covariance.diagonal().maxCoeff();
  EXPECT_LT((empirical - nominal.covariance).cwiseAbs().maxCoeff(), 0.05 * scale)
      << "empirical\n"
      << empirical << "\nfirst order\n"
      << nominal.covariance;
}

// Rendered views: a camera 1.0 m from a 9x6 board of 25 mm squares fixed at a known world pose.
class RenderedReferenceTest : public ::testing::Test {
 protected:
  // 20 frames keep ctest short; EDGETRACK_EXTRINSICS_FRAMES=100 runs the full 100.
  static int frames() {
    const char* env = std::getenv("EDGETRACK_EXTRINSICS_FRAMES");
    return env != nullptr && std::atoi(env) > 0 ? std::atoi(env) : 20;
  }

  void SetUp() override {
    board_ = *BoardSpec::parse("9x6:0.025", nullptr);
    camera_ = CameraModel::fromVerticalFov(1920, 1080, 40.0);
    // The board on a base plate, rotated and raised; the camera above and to the side of it.
    worldFromTarget_ = makePose({0.40, -0.15, 0.02}, 0.6, {0.1, 0.2, 1.0});
    const Eigen::Vector3d centre = worldFromTarget_.isometry() * Eigen::Vector3d(0.1, 0.0625, 0.0);
    Eigen::Vector3d normal = worldFromTarget_.orientation * Eigen::Vector3d(0, 0, -1);
    const Eigen::Vector3d away =
        (normal + 0.45 * (worldFromTarget_.orientation * Eigen::Vector3d(1, 0.4, 0))).normalized();
    worldFromCamera_ = test::cameraLookingAt(centre + 1.0 * away, centre);
    std::string error;
    CheckerboardOptions o;
    tracker_ = CheckerboardTracker::create(1, board_, o, &error);
    ASSERT_TRUE(tracker_) << error;
  }

  // Each frame's pose from a view rendered at camera-from-target = inverse(world_from_camera) *
  // world_from_target, the target displaced by `creepM` more each frame along world x.
  std::vector<PoseSample> observe(int frames, double noiseSigma, double creepM = 0) {
    std::vector<PoseSample> out;
    for (int i = 0; i < frames; ++i) {
      Pose target = worldFromTarget_;
      target.positionM.x() += creepM * i;
      const Pose cameraFromTarget =
          Pose::fromIsometry(worldFromCamera_.isometry().inverse() * target.isometry());
      const cv::Mat image = test::renderBoardView(board_, cameraFromTarget, camera_, noiseSigma,
                                                  static_cast<uint64_t>(i + 1));
      tracker_->reset();
      TargetObservation obs;
      tracker_->process(image, camera_, obs);
      PoseSample s;
      s.name = "frame " + std::to_string(i);
      s.cameraFromTarget = obs.pose;
      s.flags = obs.flags;
      s.covarianceValid = obs.covarianceValid;
      for (int k = 0; k < 36; ++k) s.covariance(k / 6, k % 6) = obs.covariance[k];
      out.push_back(s);
    }
    return out;
  }

  BoardSpec board_;
  CameraModel camera_;
  Pose worldFromTarget_;
  Pose worldFromCamera_;
  std::unique_ptr<CheckerboardTracker> tracker_;
};

TEST_F(RenderedReferenceTest, StillTargetGivesTheCameraWithin03MmAnd002Degree) {
  const int n = frames();
  const std::vector<PoseSample> samples = observe(n, 1.0);
  std::string error;
  const auto r = estimateReferenceExtrinsics(worldFromTarget_, Matrix6d::Zero(), samples,
                                             ReferenceOptions{}, &error);
  ASSERT_TRUE(r) << error;
  const double positionErrorM =
      (r->worldFromCamera.pose.positionM - worldFromCamera_.positionM).norm();
  const double angleErrorRad =
      rotationAngleBetween(r->worldFromCamera.pose.orientation, worldFromCamera_.orientation);
  const Eigen::Vector3d sigmaM = r->worldFromCamera.covariance.diagonal().head<3>().cwiseSqrt();
  const Eigen::Vector3d sigmaRad = r->worldFromCamera.covariance.diagonal().tail<3>().cwiseSqrt();
  std::printf(
      "reference target, 1920x1080, %d frames, noise sigma 1: camera %.4f mm and %.5f degree from "
      "the truth; frames spread %.4f mm, %.5f degree; 1-sigma position %.3f %.3f %.3f mm, angle "
      "%.4f %.4f %.4f degree\n",
      n, positionErrorM * 1e3, angleErrorRad / kDeg, r->cameraFromTarget.positionSpreadM * 1e3,
      r->cameraFromTarget.angleSpreadRad / kDeg, sigmaM.x() * 1e3, sigmaM.y() * 1e3,
      sigmaM.z() * 1e3, sigmaRad.x() / kDeg, sigmaRad.y() / kDeg, sigmaRad.z() / kDeg);
  EXPECT_LT(positionErrorM, 0.3e-3);
  EXPECT_LT(angleErrorRad, 0.02 * kDeg);
  EXPECT_EQ(r->framesWithCovariance, n);
  // The reported 1-sigma is not overconfident: the error within 4 sigma on each axis.
  const Eigen::Vector3d e = r->worldFromCamera.pose.positionM - worldFromCamera_.positionM;
  for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(e[k]), 4 * sigmaM[k] + 1e-6) << k;
}

TEST_F(RenderedReferenceTest, CreepingTargetIsRefused) {
  // 0.3 mm a frame, 3.3 mm over 12 frames.
  const std::vector<PoseSample> samples = observe(12, 1.0, 0.3e-3);
  std::string error;
  EXPECT_FALSE(estimateReferenceExtrinsics(worldFromTarget_, Matrix6d::Zero(), samples,
                                           ReferenceOptions{}, &error));
  EXPECT_NE(error.find("the target moved"), std::string::npos) << error;
}

}  // namespace
}  // namespace edgetrack
