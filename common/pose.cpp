// SPDX-License-Identifier: Apache-2.0
// Rigid poses and the error measures every module compares them with.
#include "common/pose.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace edgetrack {

Eigen::Isometry3d Pose::isometry() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = orientation.normalized().toRotationMatrix();
  t.translation() = positionM;
  return t;
}

Pose Pose::fromIsometry(const Eigen::Isometry3d& transform) {
  Pose p;
  p.positionM = transform.translation();
  p.orientation = Eigen::Quaterniond(transform.linear()).normalized();
  return p;
}

Pose Pose::fromRvecTvec(const double rvec[3], const double tvec[3]) {
  Pose p;
  const Eigen::Vector3d r(rvec[0], rvec[1], rvec[2]);
  const double angle = r.norm();
  p.orientation = angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, r / angle))
                            : Eigen::Quaterniond::Identity();
  p.positionM = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  return p;
}

void Pose::toRvecTvec(double rvec[3], double tvec[3]) const {
  const Eigen::AngleAxisd aa(orientation.normalized());
  const Eigen::Vector3d r = aa.axis() * aa.angle();
  for (int i = 0; i < 3; ++i) {
    rvec[i] = r[i];
    tvec[i] = positionM[i];
  }
}

Eigen::Quaterniond orientationFromRollPitchYaw(const RollPitchYaw& a) {
  const Eigen::AngleAxisd rz(a.rollRad, Eigen::Vector3d::UnitZ());
  const Eigen::AngleAxisd ry(a.yawRad, Eigen::Vector3d::UnitY());
  const Eigen::AngleAxisd rx(a.pitchRad, Eigen::Vector3d::UnitX());
  return (rz * ry * rx).normalized();
}

RollPitchYaw rollPitchYawFromOrientation(const Eigen::Quaterniond& q) {
  // R = Rz(c) * Ry(b) * Rx(a): the classic ZYX decomposition.
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  RollPitchYaw out;
  out.yawRad = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  out.pitchRad = std::atan2(r(2, 1), r(2, 2));
  out.rollRad = std::atan2(r(1, 0), r(0, 0));
  return out;
}

double rotationAngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const double d = std::abs(a.normalized().dot(b.normalized()));
  return 2.0 * std::acos(std::min(1.0, d));
}

double wrapAngle(double rad) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double w = std::fmod(rad + std::numbers::pi, kTwoPi);
  if (w <= 0) w += kTwoPi;
  return w - std::numbers::pi;
}

}  // namespace edgetrack
