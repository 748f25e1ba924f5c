// SPDX-License-Identifier: Apache-2.0
// Pose from tag corners: candidates refined by LM, the planar ambiguity resolved and measured.
#pragma once

#include <array>

#include <Eigen/Core>

#include "common/camera_model.h"
#include "common/pose.h"
#include "tracker/apriltag.h"
#include "tracker/observation.h"

namespace edgetrack {

/// Grey levels above minWhiteBlackDiff that a tag's cells must span to be read in tracking.
inline constexpr double kMinCodeContrast = 10.0;
/// Most pose candidates solveCandidates() compares.
inline constexpr int kMaxPoseCandidates = 8;

/// Pixels of `points` seen at `pose`; false if one is not in front of the camera.
bool projectPoints(const CameraModel& camera, const Pose& pose, const Eigen::Vector3d* points,
                   int count, Eigen::Vector2d* pixels);
inline bool projectTagCorners(const CameraModel& camera, const Pose& pose,
                              const std::array<Eigen::Vector3d, 4>& points,
                              std::array<Eigen::Vector2d, 4>& pixels) {
  return projectPoints(camera, pose, points.data(), 4, pixels.data());
}
/// Mean edge of the tag's square in the image over its cells across: pixels per cell.
double tagCellPx(const std::array<Eigen::Vector2d, 4>& corners, int widthAtBorder);

/// Refines every candidate with our LM over all `count` points (pixels in `pixels`, target
/// points in `points`), keeps the lowest error or, when the two best distinct solutions are
/// within options.ambiguityRatio of each other, the one closer to `prior`. Checks the result
/// (finite, det(R) = +1, every point in front, RMS reprojection through the distortion at most
/// maxReprojectionErrorPx) and fills pose, error, cornerCount, ambiguity, covariance and flags
/// of `out`. `normalised` is scratch of `count`. Allocation-free.
bool solveCandidates(const CameraModel& camera, const Eigen::Vector3d* points,
                     const Eigen::Vector2d* pixels, int count, Pose* candidates, int candidateCount,
                     const Pose* prior, const AprilTagOptions& options, Eigen::Vector2d* normalised,
                     TargetObservation& out);

/// One tag's pose from its four corners (pixels, tagCorner order): from `warm` and its mirrored
/// planar solution (tracking mode: allocation-free), or without it from OpenCV's IPPE_SQUARE
/// (both solutions, allocates).
bool solveSquarePose(const CameraModel& camera, const std::array<Eigen::Vector2d, 4>& corners,
                     const std::array<Eigen::Vector3d, 4>& points, double sizeM,
                     const AprilTagOptions& options, const Pose* warm, const Pose* prior,
                     TargetObservation& out);

/// The covariance of a tag's pose (TargetObservation::covariance's layout: translation in m, then
/// the rotation vector in rad, camera frame) from its four corners' covariance (px^2, 8 x 8, x0 y0
/// x1 y1 ...): the least-squares pose's sensitivity to the corners, through the distortion,
/// applied to it. False when the geometry is degenerate. Allocation-free.
bool squarePoseCovariance(const CameraModel& camera, const Pose& pose,
                          const std::array<Eigen::Vector3d, 4>& points,
                          const Eigen::Matrix<double, 8, 8>& cornerCovariance,
                          std::array<double, 36>& covariance);

}  // namespace edgetrack
