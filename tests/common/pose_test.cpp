// SPDX-License-Identifier: Apache-2.0
// Tests of the pose type and its angle conventions.
#include "common/pose.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(PoseTest, RvecTvecRoundTrip) {
  const double rvec[3] = {0.1, -0.4, 0.25};
  const double tvec[3] = {0.01, -0.02, 0.3};
  const Pose dut_ = Pose::fromRvecTvec(rvec, tvec);
  double r2[3], t2[3];
  dut_.toRvecTvec(r2, t2);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(r2[i], rvec[i], 1e-12);
    EXPECT_DOUBLE_EQ(t2[i], tvec[i]);
  }
}

TEST(PoseTest, ZeroRvecIsIdentity) {
  const double zero[3] = {0, 0, 0};
  const Pose dut_ = Pose::fromRvecTvec(zero, zero);
  EXPECT_NEAR(rotationAngleBetween(dut_.orientation, Eigen::Quaterniond::Identity()), 0, 1e-12);
}

TEST(PoseTest, IsometryMapsTargetPointsIntoCamera) {
  Pose dut_;
  dut_.positionM = Eigen::Vector3d(0, 0, 0.3);
  dut_.orientation =
      Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d p = dut_.isometry() * Eigen::Vector3d(0.01, 0, 0);
  EXPECT_NEAR(p.x(), 0, 1e-12);
  EXPECT_NEAR(p.y(), 0.01, 1e-12);
  EXPECT_NEAR(p.z(), 0.3, 1e-12);
}

TEST(RollPitchYawTest, RollTurnsAboutOpticalAxis) {
  const Eigen::Quaterniond q = orientationFromRollPitchYaw({90 * kDeg, 0, 0});
  const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(x.y(), 1.0, 1e-12);  // x right turns to y down: clockwise as the camera sees it
}

TEST(RollPitchYawTest, RoundTripInsideRange) {
  for (double roll : {-170.0, -45.0, 0.0, 30.0, 179.0}) {
    for (double pitch : {-60.0, 0.0, 45.0}) {
      for (double yaw : {-75.0, 0.0, 20.0}) {
        const RollPitchYaw in{roll * kDeg, pitch * kDeg, yaw * kDeg};
        const RollPitchYaw out = rollPitchYawFromOrientation(orientationFromRollPitchYaw(in));
        EXPECT_NEAR(out.rollRad, in.rollRad, 1e-9) << roll << " " << pitch << " " << yaw;
        EXPECT_NEAR(out.pitchRad, in.pitchRad, 1e-9);
        EXPECT_NEAR(out.yawRad, in.yawRad, 1e-9);
      }
    }
  }
}

TEST(RotationAngleTest, IgnoresQuaternionSign) {
  const Eigen::Quaterniond a = orientationFromRollPitchYaw({0.3, 0.2, 0.1});
  const Eigen::Quaterniond b(-a.w(), -a.x(), -a.y(), -a.z());
  EXPECT_NEAR(rotationAngleBetween(a, b), 0, 1e-7);
  const Eigen::Quaterniond c =
      a * Eigen::Quaterniond(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(rotationAngleBetween(a, c), 0.01, 1e-9);
}

TEST(WrapAngleTest, WrapsIntoHalfOpenRange) {
  EXPECT_NEAR(wrapAngle(3 * std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(wrapAngle(-std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(wrapAngle(0.5), 0.5, 1e-15);
  EXPECT_NEAR(wrapAngle(-0.5 - 4 * std::numbers::pi), -0.5, 1e-12);
}

}  // namespace
}  // namespace edgetrack
