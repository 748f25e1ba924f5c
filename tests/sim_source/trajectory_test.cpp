// SPDX-License-Identifier: Apache-2.0
// Tests of the static and scripted target trajectories.
#include "sim_source/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/camera_model.h"
#include "sim_source/renderer.h"

namespace edgetrack {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(StaticTrajectoryTest, ReturnsItsPoseAtAnyTime) {
  Pose pose;
  pose.positionM = Eigen::Vector3d(0.01, -0.02, 0.4);
  pose.orientation = orientationFromRollPitchYaw({.rollRad = 0.1, .pitchRad = 0.2, .yawRad = 0.3});
  const StaticTrajectory dut_(pose);
  for (double t : {0.0, 1.5, 1e6}) {
    EXPECT_EQ(dut_.at(t).positionM, pose.positionM);
    EXPECT_EQ(dut_.at(t).orientation.coeffs(), pose.orientation.coeffs());
  }
}

class ScriptedTrajectoryTest : public ::testing::Test {
 protected:
  static ScriptedTrajectoryParams params() {
    ScriptedTrajectoryParams p;
    p.pivotInTargetM = checkerboardCentreM(CheckerboardPattern{});
    return p;
  }
  ScriptedTrajectory dut_{params()};
};

TEST_F(ScriptedTrajectoryTest, RepeatsEveryPeriod) {
  for (double t : {0.0, 1.3, 4.7, 9.9}) {
    const Pose a = dut_.at(t);
    const Pose b = dut_.at(t + dut_.params().periodS);
    EXPECT_LT((a.positionM - b.positionM).norm(), 1e-12);
    EXPECT_LT(rotationAngleBetween(a.orientation, b.orientation), 1e-9);
  }
}

TEST_F(ScriptedTrajectoryTest, ActuallyMoves) {
  const Pose a = dut_.at(0);
  const Pose b = dut_.at(2.5);
  EXPECT_GT((a.positionM - b.positionM).norm(), 0.02);
  EXPECT_GT(rotationAngleBetween(a.orientation, b.orientation), 5 * kDeg);
}

TEST_F(ScriptedTrajectoryTest, StaysWithinTiltRollAndDepthLimits) {
  const ScriptedTrajectoryParams& p = dut_.params();
  double maxTilt = 0;
  double maxRoll = 0;
  for (double t = 0; t < p.periodS; t += 0.01) {
    const Pose pose = dut_.at(t);
    const Eigen::Vector3d normal = pose.orientation * Eigen::Vector3d::UnitZ();
    maxTilt = std::max(maxTilt, std::acos(std::clamp(normal.z(), -1.0, 1.0)));
    maxRoll = std::max(maxRoll, std::abs(rollPitchYawFromOrientation(pose.orientation).rollRad));
    const Eigen::Vector3d pivot = pose.orientation * p.pivotInTargetM + pose.positionM;
    EXPECT_GE(pivot.z(), p.nominalDistanceM - p.depthAmplitudeM - 1e-12);
    EXPECT_LE(pivot.z(), p.nominalDistanceM + p.depthAmplitudeM + 1e-12);
  }
  EXPECT_LE(maxTilt, p.maxTiltDeg * kDeg + 1e-9);
  EXPECT_GT(maxTilt, 0.9 * p.maxTiltDeg * kDeg);  // and uses most of the range
  EXPECT_LE(maxRoll, p.rollAmplitudeDeg * kDeg + 1e-9);
  EXPECT_GT(maxRoll, 0.9 * p.rollAmplitudeDeg * kDeg);
}

TEST_F(ScriptedTrajectoryTest, KeepsTheWholeBoardInTheDefaultView) {
  const CameraModel camera = CameraModel::fromVerticalFov(1920, 1080, 60.0);
  const CheckerboardPattern board;
  const double s = board.squareSizeM;
  const double m = board.marginM;
  for (double t = 0; t < dut_.params().periodS; t += 0.05) {
    const Pose pose = dut_.at(t);
    for (double x : {-s - m, (board.squaresX - 1) * s + m}) {
      for (double y : {-s - m, (board.squaresY - 1) * s + m}) {
        const Eigen::Vector3d p = pose.orientation * Eigen::Vector3d(x, y, 0) + pose.positionM;
        const double u = camera.fx * p.x() / p.z() + camera.cx;
        const double v = camera.fy * p.y() / p.z() + camera.cy;
        EXPECT_GT(u, 50);
        EXPECT_LT(u, camera.width - 50);
        EXPECT_GT(v, 50);
        EXPECT_LT(v, camera.height - 50);
      }
    }
  }
}

TEST_F(ScriptedTrajectoryTest, IsSmooth) {
  // No jumps: the pose changes by a bounded amount per millisecond everywhere.
  constexpr double kDt = 0.001;
  for (double t = 0; t < dut_.params().periodS; t += kDt) {
    const Pose a = dut_.at(t);
    const Pose b = dut_.at(t + kDt);
    EXPECT_LT((a.positionM - b.positionM).norm(), 0.5 * kDt);                  // < 0.5 m/s
    EXPECT_LT(rotationAngleBetween(a.orientation, b.orientation), 2.0 * kDt);  // < 2 rad/s
  }
}

}  // namespace
}  // namespace edgetrack
