// SPDX-License-Identifier: Apache-2.0
// Rigid poses and the error measures every module compares them with.
#pragma once

#include <Eigen/Geometry>

namespace edgetrack {

/// A rigid transform taking points from a target frame into the camera frame:
/// p_camera = orientation * p_target + positionM. Camera frame is OpenCV's (x right, y down,
/// z forward); units are metres.
struct Pose {
  Eigen::Vector3d positionM = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  Eigen::Isometry3d isometry() const;
  static Pose fromIsometry(const Eigen::Isometry3d& transform);
  /// From an OpenCV Rodrigues rotation vector and translation (metres).
  static Pose fromRvecTvec(const double rvec[3], const double tvec[3]);
  void toRvecTvec(double rvec[3], double tvec[3]) const;
};

/// Tilt angles in radians of a target relative to facing the camera, as the test bed varies them:
/// roll about the camera's optical axis (z), pitch about camera x, yaw about camera y.
/// orientationFromRollPitchYaw gives the exact composition.
struct RollPitchYaw {
  double rollRad = 0;
  double pitchRad = 0;
  double yawRad = 0;
};

/// The orientation of a target facing the camera, tilted by pitch (about camera x), then yaw
/// (about camera y), then rolled about the camera's optical axis z:
/// R = Rz(roll) * Ry(yaw) * Rx(pitch). Zero angles give the identity: the target's x right, y down,
/// z pointing away from the camera, its printed face seen head-on.
Eigen::Quaterniond orientationFromRollPitchYaw(const RollPitchYaw& angles);
/// Inverse of orientationFromRollPitchYaw (angles in (-pi, pi]).
RollPitchYaw rollPitchYawFromOrientation(const Eigen::Quaterniond& q);

/// Angle in radians of the rotation that takes `a` to `b` (0 .. pi).
double rotationAngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

/// Wraps an angle to (-pi, pi].
double wrapAngle(double rad);

}  // namespace edgetrack
