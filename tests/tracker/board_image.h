// SPDX-License-Identifier: Apache-2.0
// A small CPU renderer of the board convention, so tracker tests need not wait for sim_source.
#pragma once

#include <cstdint>

#include <opencv2/core/mat.hpp>

#include "common/camera_model.h"
#include "common/pose.h"
#include "tracker/board.h"

namespace edgetrack::test {

struct BoardImageOptions {
  int supersample = 8;  ///< CPU fallback: samples per pixel side where a pixel straddles an edge
  uint8_t black = 30;
  uint8_t white = 220;
  uint8_t background = 120;
};

/// Renders `board` (the frame of board.h, with a white margin one square wide) seen by `camera`
/// at `boardToCamera`, into a camera-sized CV_8UC1 image. Pixel centres are at integer
/// coordinates (OpenCV's convention); each pixel is the mean of the pattern over its square
/// footprint. Without distortion the synthetic camera's renderer draws it (exact filtering; needs
/// EGL, throws std::runtime_error without it); with distortion a CPU fallback samples it on a
/// supersample x supersample grid through the distortion.
cv::Mat renderBoard(const BoardSpec& board, const Pose& boardToCamera, const CameraModel& camera,
                    const BoardImageOptions& options = {});

/// The pose that puts the board's centre on the optical axis at distanceM, tilted and rolled as
/// orientationFromRollPitchYaw describes (about the board's centre).
Pose boardPoseFacing(const BoardSpec& board, double distanceM, const RollPitchYaw& angles);

}  // namespace edgetrack::test
