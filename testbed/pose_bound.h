// SPDX-License-Identifier: Apache-2.0
// The Cramer-Rao bound on a board's pose from one frame's pixels: the best any estimator can do.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "common/camera_model.h"
#include "common/pose.h"
#include "sim_source/renderer.h"

namespace edgetrack::testbed {

/// The Cramer-Rao lower bound on a planar board's pose from one frame.
///
/// Parameters: the board origin's position (camera frame, metres) and a small rotation about the
/// camera axes through that origin (radians), the six a pose is published in. Only the geometry
/// counts: each pixel's information is the motion of the pattern under it, J = -grad(I) . dp/dq,
/// weighted by its noise, F = sum J J^T / var. Brightness that depends on the pose (the light's
/// angle) is not counted, because no tracker knows the light. Neither is the paper's outline
/// against the background: only pixels whose ray meets the board within the squares and half
/// of the white margin count, since a printed sheet's margin is not known to the tenth of a
/// millimetre. So it is a bound on what the printed squares can tell.
///
/// Any unbiased estimator's error covariance is at least covariance() (in the matrix sense), so
/// its per-axis RMS error over many frames is at least the bound's; a tracker within a factor of
/// the bound has that factor left to gain, one at the bound has nothing.
struct PoseBound {
  bool valid = false;  ///< false when the frame holds too little of the board to bound anything
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  ///< its inverse
  int pixels = 0;  ///< pixels that carried information
  /// With an observed frame: the linearised maximum-likelihood estimate of how far its board is
  /// from `truth`, covariance * sum J (observed - mean) / var, in the same six parameters. For
  /// a frame rendered a little off `truth` it recovers the offset, with the bound's covariance:
  /// the estimator that attains the bound (tests check the bound's scale with it).
  Eigen::Matrix<double, 6, 1> step = Eigen::Matrix<double, 6, 1>::Zero();
};

/// `mean` and `variance` are the frame's noise-free grey levels and their noise variances
/// (SensorModel::expected(), camera-sized, rows packed), `board` and `truth` the board that was
/// rendered and where. Pixels within 3 of the frame's border are left out (the gradient needs
/// two either side). `observed` (camera-sized 8-bit frame, rows packed) is optional: it gives
/// PoseBound::step. Allocates (a test-bed tool, not the frame path).
PoseBound boardPoseBound(const float* mean, const double* variance, const CameraModel& camera,
                         const CheckerboardPattern& board, const Pose& truth,
                         const uint8_t* observed = nullptr);

/// Standard deviations, millimetres, of the bound on the origin's x, y, z and on its position
/// along the line of sight from the camera to the origin (the test bed's "range").
struct PositionBoundMm {
  double x = 0, y = 0, z = 0, range = 0;
};
PositionBoundMm positionBoundMm(const Eigen::Matrix3d& positionCovarianceM2,
                                const Eigen::Vector3d& originM);

}  // namespace edgetrack::testbed
