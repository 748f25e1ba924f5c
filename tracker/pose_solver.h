// SPDX-License-Identifier: Apache-2.0
// A fixed-size Levenberg-Marquardt pose refinement, free of the rotation vector's singularity.
#pragma once

#include <array>
#include <cstddef>

#include <Eigen/Core>

#include "common/pose.h"

namespace edgetrack {

struct PoseSolverOptions {
  int maxIterations = 30;
  /// Stop when the update's norm (rad and m) falls below this: 1e-10 m is a thousandth of the
  /// smallest error the test bed reports; below it the steps are rounding noise.
  double stepTolerance = 1e-10;
};

struct PoseSolverResult {
  bool converged = false;
  int iterations = 0;
  double rmsPx = 0;  ///< RMS residual, in pixels of the normalised-plane scaling (fx, fy)
  /// Row-major 6x6 covariance of (x, y, z [m], rx, ry, rz [rad]): translation, then the rotation
  /// perturbation in the camera frame (R' = Exp(r) R); sigma^2 (J^T J)^-1 with sigma^2 from the
  /// residuals. Valid only if covarianceValid.
  std::array<double, 36> covariance{};
  bool covarianceValid = false;
};

/// Refines `pose` (target -> camera) so that the target points project onto the observed points.
///
/// Observations are undistorted normalised image coordinates ((u - cx) / fx, ...); residuals are
/// weighted by fx and fy so the cost is in pixels. The rotation is updated multiplicatively,
/// R <- Exp(w) R, so nothing degenerates at 180 degrees, where OpenCV's rotation-vector
/// refinement (solvePnPRefineLM) stalls. Fixed-size normal equations: it does not allocate.
///
/// Returns false (pose untouched) if fewer than 4 points are given or the result is not finite.
bool refinePose(const Eigen::Vector3d* targetPoints, const Eigen::Vector2d* normalised,
                std::size_t count, double fx, double fy, Pose& pose, PoseSolverResult* result,
                const PoseSolverOptions& options = {});

}  // namespace edgetrack
