// SPDX-License-Identifier: Apache-2.0
// OpenCV's lens model (k1, k2, p1, p2, k3) for single points, without allocating.
#pragma once

#include <Eigen/Core>

#include "common/camera_model.h"

namespace edgetrack {

/// Normalised undistorted coordinates -> pixel, as cv::projectPoints does for a point at z = 1.
Eigen::Vector2d distortToPixel(const CameraModel& camera, const Eigen::Vector2d& normalised);

/// Pixel -> normalised undistorted coordinates, as cv::undistortPoints does (fixed-point iteration
/// of the inverse model), run to convergence rather than OpenCV's default five iterations.
Eigen::Vector2d undistortFromPixel(const CameraModel& camera, const Eigen::Vector2d& pixel);

/// Pixel -> the same ray's pixel in the camera's undistorted (pinhole) image, where straight
/// lines stay straight; the identity without distortion.
Eigen::Vector2d pinholePixel(const CameraModel& camera, const Eigen::Vector2d& pixel);

/// The inverse: a pixel of the undistorted image -> the pixel the lens puts that ray on.
Eigen::Vector2d lensPixel(const CameraModel& camera, const Eigen::Vector2d& pinhole);

}  // namespace edgetrack
