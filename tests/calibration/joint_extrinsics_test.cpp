// SPDX-License-Identifier: Apache-2.0
// Tests of calibration/joint_extrinsics.h: three rendered cameras around a board moved about.
#include "calibration/joint_extrinsics.h"

#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "board_views.h"
#include "tracker/checkerboard_tracker.h"

namespace edgetrack {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180;
constexpr int kCameras = 3;
constexpr int kFrames = 24;

Eigen::Vector3d towards(double angleDeg) {
  // From the volume's centre towards a camera at this angle about world y (0: camera 0).
  return {std::sin(angleDeg * kDeg), 0.0, -std::cos(angleDeg * kDeg)};
}

// Cameras at 0, 70 and 140 degrees about the world's y axis, 1.2 m from the centre of the
// volume; camera 0 is the world. The board faces between cameras 0 and 1 in the first half of
// the frames and between 1 and 2 in the second: cameras 0 and 2 see its back, never it, at the
// same time, so camera 2 is chained through camera 1.
class JointExtrinsicsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    board_ = *BoardSpec::parse("9x6:0.025", nullptr);
    const Eigen::Vector3d centre(0, 0, 1.2);
    const double angles[kCameras] = {0, 70, 140};
    CameraModel camera = CameraModel::fromVerticalFov(1280, 720, 40.0);
    for (int c = 0; c < kCameras; ++c) {
      cameras_.push_back(camera);
      worldFromCamera_.push_back(test::cameraLookingAt(centre + 1.2 * towards(angles[c]), centre));
    }
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    std::string error;
    auto tracker = CheckerboardTracker::create(1, board_, CheckerboardOptions{}, &error);
    ASSERT_TRUE(tracker) << error;
    for (int f = 0; f < kFrames; ++f) {
      const double facingDeg = f < kFrames / 2 ? 35 : 105;
      Eigen::Vector3d facing = towards(facingDeg + 10 * u(rng));
      facing.y() += 0.2 * u(rng);
      const Eigen::Vector3d at =
          centre + Eigen::Vector3d(0.12 * u(rng), 0.08 * u(rng), 0.12 * u(rng));
      Pose worldFromTarget = test::boardFacing(board_, at, facing);
      // Roll the board about its normal too.
      const Eigen::Vector3d pivot = at;
      const Eigen::Quaterniond roll(Eigen::AngleAxisd(0.4 * u(rng), facing.normalized()));
      worldFromTarget.orientation = roll * worldFromTarget.orientation;
      worldFromTarget.positionM = pivot + roll * (worldFromTarget.positionM - pivot);
      for (int c = 0; c < kCameras; ++c) {
        const Pose cameraFromTarget = Pose::fromIsometry(worldFromCamera_[c].isometry().inverse() *
                                                         worldFromTarget.isometry());
        const cv::Mat image =
            test::renderBoardView(board_, cameraFromTarget, cameras_[c], 1.0, 100 * f + c);
        BoardSighting s;
        s.camera = c;
        s.frame = f;
        if (sightBoard(*tracker, image, cameras_[c], s)) sightings_.push_back(s);
      }
    }
  }

  static void expectNearTruth(const JointResult& r, double maxMm, double maxDeg) {
    for (int c = 1; c < kCameras; ++c) {
      const Pose& est = r.referenceFromCamera[c].pose;
      const Pose& truth = worldFromCamera_[c];
      const double mm = (est.positionM - truth.positionM).norm() * 1e3;
      const double deg = rotationAngleBetween(est.orientation, truth.orientation) / kDeg;
      const Eigen::Matrix<double, 6, 1> sigma =
          r.referenceFromCamera[c].covariance.diagonal().cwiseSqrt();
      std::printf(
          "camera %d: %.4f mm, %.5f degree from the truth; RMS %.4f px over %d sightings; "
          "1-sigma %.3f %.3f %.3f mm, %.4f %.4f %.4f degree; chained from camera %d over %d "
          "frames\n",
          c, mm, deg, r.cameraRmsPx[c], r.cameraSightings[c], sigma[0] * 1e3, sigma[1] * 1e3,
          sigma[2] * 1e3, sigma[3] / kDeg, sigma[4] / kDeg, sigma[5] / kDeg, r.parent[c],
          r.sharedFrames[c]);
      EXPECT_LT(mm, maxMm) << "camera " << c;
      EXPECT_LT(deg, maxDeg) << "camera " << c;
    }
  }

  static BoardSpec board_;
  static std::vector<CameraModel> cameras_;
  static std::vector<Pose> worldFromCamera_;
  static std::vector<BoardSighting> sightings_;
};

BoardSpec JointExtrinsicsTest::board_;
std::vector<CameraModel> JointExtrinsicsTest::cameras_;
std::vector<Pose> JointExtrinsicsTest::worldFromCamera_;
std::vector<BoardSighting> JointExtrinsicsTest::sightings_;

TEST_F(JointExtrinsicsTest, EveryCameraWithin05MmAnd003DegreeOfTheTruth) {
  std::string error;
  const auto r =
      solveJointExtrinsics(cameras_, board_, sightings_, kFrames, JointOptions{}, &error);
  ASSERT_TRUE(r) << error;
  std::printf("%zu sightings, %d frames used, %d outliers, RMS %.4f px, %d iterations\n",
              sightings_.size(), r->framesUsed, r->outlierFrames, r->rmsPx, r->iterations);
  EXPECT_EQ(r->outlierFrames, 0);
  EXPECT_GE(r->framesUsed, kFrames - 2);
  expectNearTruth(*r, 0.5, 0.03);
}

TEST_F(JointExtrinsicsTest, CameraNeverSeenWithTheReferenceIsChainedThroughAnother) {
  int together = 0;
  for (const BoardSighting& a : sightings_)
    for (const BoardSighting& b : sightings_)
      together += a.frame == b.frame && a.camera == 0 && b.camera == 2;
  EXPECT_EQ(together, 0);
  std::string error;
  const auto r =
      solveJointExtrinsics(cameras_, board_, sightings_, kFrames, JointOptions{}, &error);
  ASSERT_TRUE(r) << error;
  EXPECT_EQ(r->parent[0], -1);
  EXPECT_EQ(r->parent[1], 0);
  EXPECT_EQ(r->parent[2], 1);
}

TEST_F(JointExtrinsicsTest, OutlierFrameIsDroppedAndCounted) {
  std::vector<BoardSighting> corrupted = sightings_;
  int frame = -1;
  for (BoardSighting& s : corrupted) {
    if (s.camera == 1 && frame < 0) frame = s.frame;
    if (s.camera == 1 && s.frame == frame) {
      // Half of the corners displaced by 3 px: a misdetection.
      for (std::size_t k = 0; k < s.cornersPx.size() / 2; ++k) s.cornersPx[k].x() += 3.0;
    }
  }
  ASSERT_GE(frame, 0);
  std::string error;
  const auto r = solveJointExtrinsics(cameras_, board_, corrupted, kFrames, JointOptions{}, &error);
  ASSERT_TRUE(r) << error;
  EXPECT_EQ(r->outlierFrames, 1);
  EXPECT_TRUE(r->frameOutlier[frame]);
  expectNearTruth(*r, 0.5, 0.03);
}

TEST_F(JointExtrinsicsTest, CameraWithoutSharedFramesIsRefused) {
  std::vector<BoardSighting> without;
  for (const BoardSighting& s : sightings_)
    if (s.camera != 1) without.push_back(s);
  std::string error;
  EXPECT_FALSE(solveJointExtrinsics(cameras_, board_, without, kFrames, JointOptions{}, &error));
  EXPECT_NE(error.find("never saw the board in the same frame"), std::string::npos) << error;
}

}  // namespace
}  // namespace edgetrack
