// SPDX-License-Identifier: Apache-2.0
// Where a synthetic target is at each moment: a fixed pose or the scripted demo motion.
#include "sim_source/trajectory.h"

#include <cmath>
#include <numbers>

namespace edgetrack {

Pose StaticTrajectory::at(double /*tSeconds*/) const { return pose_; }

Pose ScriptedTrajectory::at(double tSeconds) const {
  const ScriptedTrajectoryParams& p = params_;
  constexpr double kDegToRad = std::numbers::pi / 180.0;
  const double phase = p.periodS > 0 ? 2.0 * std::numbers::pi * tSeconds / p.periodS : 0.0;

  // Tilt: magnitude |sin| in [0, max], direction turning once per period. Splitting it as
  // pitch = m cos(d), yaw = m sin(d) keeps the normal's angle to the optical axis at most m.
  const double tilt = p.maxTiltDeg * kDegToRad * std::sin(2.0 * phase + 0.5);
  RollPitchYaw angles;
  angles.pitchRad = tilt * std::cos(phase);
  angles.yawRad = tilt * std::sin(phase);
  angles.rollRad = p.rollAmplitudeDeg * kDegToRad * std::sin(phase + 1.0);

  const Eigen::Vector3d pivotCam(p.lateralAmplitudeXM * std::sin(phase),
                                 p.lateralAmplitudeYM * std::sin(2.0 * phase),
                                 p.nominalDistanceM + p.depthAmplitudeM * std::cos(phase));
  Pose pose;
  pose.orientation = orientationFromRollPitchYaw(angles);
  // Place the target so its pivot lands on the path: p_cam = R * pivot + position.
  pose.positionM = pivotCam - pose.orientation * p.pivotInTargetM;
  return pose;
}

}  // namespace edgetrack
