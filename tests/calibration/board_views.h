// SPDX-License-Identifier: Apache-2.0
// Rendered views of one board for the calibration tests: the synthetic camera's exact renderer.
#pragma once

#include <cstdint>

#include <opencv2/core/mat.hpp>

#include "common/camera_model.h"
#include "common/pose.h"
#include "tracker/board.h"

namespace edgetrack::test {

/// `board` (white margin one square wide) at `cameraFromTarget`, seen by `camera`, as an 8-bit
/// grey image; with `noiseSigma` > 0, Gaussian noise of that many grey levels drawn from `seed`.
/// Uniform lighting (black 30, white 220, background 110); the back of the board is a dull grey.
/// Throws std::runtime_error without EGL.
cv::Mat renderBoardView(const BoardSpec& board, const Pose& cameraFromTarget,
                        const CameraModel& camera, double noiseSigma = 0, uint64_t seed = 1);

/// A camera at `positionM` in the world looking at `lookAtM`, its image rows along +y of the
/// world as far as the view allows: the world-from-camera pose.
Pose cameraLookingAt(const Eigen::Vector3d& positionM, const Eigen::Vector3d& lookAtM);

/// The pose of `board` whose centre is at `centreM` and whose printed face looks along
/// `facing` (unit or not), with image-down roughly along world +y.
Pose boardFacing(const BoardSpec& board, const Eigen::Vector3d& centreM,
                 const Eigen::Vector3d& facing);

}  // namespace edgetrack::test
