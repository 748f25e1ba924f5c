// SPDX-License-Identifier: Apache-2.0
// A camera's pose in the world frame, its file, and the mapping of camera-frame poses into it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "common/pose.h"

namespace edgetrack {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Where one camera sits in the world frame of the cell.
///
/// Conventions (the same as lcmt_pose's, with "camera" read as the target and "world" as the
/// camera):
/// - `worldFromCamera` takes points from the camera frame (OpenCV's: x right, y down, z forward)
///   into the world frame: p_world = R * p_camera + t, metres.
/// - A 6x6 covariance is over (x, y, z) [m] then (rx, ry, rz) [rad]: the position perturbed
///   additively and the rotation perturbed on the left by a rotation vector, both in the frame
///   the pose is expressed in (the world frame here, the camera frame for a tracker pose):
///   t_true = t + dp, R_true = exp([dtheta]x) * R.
struct Extrinsics {
  int32_t cameraId = 0;
  Pose worldFromCamera;
  /// Uncertainty of worldFromCamera; zero means "taken as exact", not "unknown".
  Matrix6d covariance = Matrix6d::Zero();
  /// When the extrinsics were determined (free text, ISO 8601 recommended).
  std::string date;
  /// How they were determined (free text, e.g. "surveyed", "board seen by two cameras").
  std::string method;

  /// Empty if usable; else what is wrong (non-unit quaternion, non-finite value, a covariance
  /// that is not symmetric positive semi-definite).
  std::string validate() const;
};

/// A pose with its 6x6 covariance in the convention above.
struct PoseWithCovariance {
  Pose pose;
  Matrix6d covariance = Matrix6d::Zero();
};

/// Maps a target pose measured in the camera frame into the world frame:
/// T_world_target = T_world_camera * T_camera_target. Its covariance is
///   J_m * C_m * J_m^T + J_e * C_e * J_e^T,
/// with J_m = diag(R, R) (R the camera's rotation in the world: the measurement's perturbations
/// rotated into the world frame) and J_e = [I, -[R t_m]x; 0, I] (the extrinsics' rotation error
/// also swings the target's position about the camera's centre, by the lever arm R t_m): the
/// first-order Jacobians of the composition, what the SE(3) adjoint becomes when the position is
/// perturbed additively. The two errors are taken as independent. Allocation-free.
PoseWithCovariance toWorld(const Extrinsics& extrinsics, const Pose& cameraFromTarget,
                           const Matrix6d& covarianceCamera);

/// Reads an extrinsics file: a YAML mapping (OpenCV FileStorage, `%YAML:1.0` header) with
///   camera_id: int
///   date: "2026-12-01"                    # text; quoted, or the reader fails on a bare date
///   method: "surveyed"                    # text
///   position_m: [x, y, z]                 # t of worldFromCamera, metres
///   orientation_wxyz: [w, x, y, z]        # unit quaternion of R (norm within 1e-6 of 1)
///   covariance: !!opencv-matrix 6x6       # optional, in the convention above; absent = zero
/// Returns nullopt and sets *error (if non-null) to a message naming the file and the key when
/// the file is missing, unreadable, or holds a wrong value. Unknown keys are errors. Allocates:
/// for start-up, not for a message path.
std::optional<Extrinsics> loadExtrinsicsFile(const std::string& path, std::string* error);

/// Writes `extrinsics` in the layout loadExtrinsicsFile reads, refusing values that fail
/// Extrinsics::validate(). Returns false and sets *error (if non-null) on failure.
bool saveExtrinsicsFile(const std::string& path, const Extrinsics& extrinsics, std::string* error);

/// [v]x, the matrix of the cross product v x (.).
Eigen::Matrix3d skew(const Eigen::Vector3d& v);

}  // namespace edgetrack
