// SPDX-License-Identifier: Apache-2.0
// Extrinsics from a target at a known world pose: the frames' poses averaged on SE(3), composed.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/pose.h"
#include "fusion/extrinsics.h"

namespace edgetrack {

/// One frame's camera-from-target pose, as the tracker (or lcmt_pose) gave it.
struct PoseSample {
  std::string name;  ///< where it came from (an image file, "sequence 123"), for messages
  Pose cameraFromTarget;
  /// In the camera frame, the convention of fusion/extrinsics.h; read only if covarianceValid.
  Matrix6d covariance = Matrix6d::Zero();
  bool covarianceValid = false;
  uint32_t flags = 0;  ///< obsflags bits (tracker/observation.h)
};

/// The mean of several poses of one rigid transform and how far the poses lie from it.
struct PoseAverage {
  Pose mean;  ///< position: the arithmetic mean; orientation: the Karcher mean on SO(3)
  int count = 0;
  /// Standard deviation about the mean (N - 1 in the denominator; 0 for one pose): of the
  /// position, per axis and as the RMS distance, and of the angle of each orientation from the
  /// mean, metres and radians.
  Eigen::Vector3d positionStdM = Eigen::Vector3d::Zero();
  double positionSpreadM = 0;
  double angleSpreadRad = 0;
  /// The largest distance and angle of one pose from the mean.
  double maxPositionDeviationM = 0;
  double maxAngleDeviationRad = 0;
  /// Distance and angle between the mean of the first half of the poses and that of the second:
  /// a target that moved once (knocked) or crept shows here more than in the spread.
  double driftPositionM = 0;
  double driftAngleRad = 0;
  /// The poses' scatter about the mean in the convention of fusion/extrinsics.h (position
  /// additive, rotation vector on the left, in the frame the poses are expressed in).
  Matrix6d sampleCovariance = Matrix6d::Zero();
};

/// Averages `poses` (at least one): the orientation is the Karcher (geodesic least-squares) mean,
/// started from the quaternion average (the principal eigenvector of sum q q^T, which ignores the
/// signs of the quaternions), the position the arithmetic mean.
PoseAverage averagePoses(const std::vector<Pose>& poses);

/// T_world_camera = T_world_target * inverse(T_camera_target) with its covariance: the
/// measurement's (in the camera frame) and the target's world pose's (in the world frame), both
/// in the convention of fusion/extrinsics.h, taken as independent and propagated to first order.
PoseWithCovariance worldFromCameraOf(const Pose& worldFromTarget, const Matrix6d& targetCovariance,
                                     const Pose& cameraFromTarget,
                                     const Matrix6d& measurementCovariance);

struct ReferenceOptions {
  int minFrames = 10;
  /// A target whose poses spread more than this (standard deviation of the position, of the
  /// angle), or whose first and second halves differ by more, is taken to have moved.
  double maxSpreadM = 1e-3;
  double maxSpreadRad = 0.1 * 3.14159265358979323846 / 180;
};

struct ReferenceResult {
  PoseWithCovariance worldFromCamera;
  PoseAverage cameraFromTarget;  ///< the frames' average and spread
  /// The covariance of the averaged camera-from-target pose that went into worldFromCamera: the
  /// frames' mean tracker covariance (still frames of one scene share its systematic errors, so
  /// averaging them does not shrink it) plus the scatter's covariance over N (the mean's own
  /// uncertainty from the spread). Without tracker covariances, the scatter's covariance itself
  /// stands in for one frame's.
  Matrix6d measurementCovariance = Matrix6d::Zero();
  int framesWithCovariance = 0;
};

/// The camera's extrinsics from `samples` of a target fixed at `worldFromTarget` (with
/// `targetCovariance`, zero if taken as exact). Refuses, with nullopt and *error saying why and
/// naming the frame where there is one: a pose flagged kAmbiguous (a planar flip would bias the
/// mean), a pose not flagged kFound, fewer than options.minFrames poses, a target that moved
/// (see ReferenceOptions). Allocates: not for the frame path.
std::optional<ReferenceResult> estimateReferenceExtrinsics(const Pose& worldFromTarget,
                                                           const Matrix6d& targetCovariance,
                                                           const std::vector<PoseSample>& samples,
                                                           const ReferenceOptions& options,
                                                           std::string* error);

/// log of a rotation: its rotation vector (angle in [0, pi] times the unit axis), radians.
Eigen::Vector3d rotationVector(const Eigen::Quaterniond& q);
/// exp of a rotation vector.
Eigen::Quaterniond quaternionFromRotationVector(const Eigen::Vector3d& v);

}  // namespace edgetrack
