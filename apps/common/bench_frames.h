// SPDX-License-Identifier: Apache-2.0
// Pre-rendered frames of a moving board for the benchmark and the allocation test.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "capture/memory_source.h"
#include "common/camera_model.h"

namespace edgetrack {

/// `count` 1920x1080 GRAY8 frames of the prototype's board (9x6 inner corners, 5 mm, target id 1)
/// moving along a closed loop around `distanceM`: replayed in a circle, every step between frames
/// is a small motion, as from a camera at 30 Hz, so tracking never has to jump. Ground truth
/// attached. Empty on failure (no EGL), with *error set.
std::vector<MemorySource::Image> renderBoardLoop(int count, std::string* error,
                                                 double distanceM = 0.3);

/// One frame of the same camera with no board: the sky background only.
std::vector<MemorySource::Image> renderEmptyFrame(std::string* error);

/// The research prototype's solver, as its Flask server ran it on each picture, for the 9x6 board
/// of 5 mm: findChessboardCorners (adaptive threshold + normalise), cornerSubPix (11x11),
/// solvePnP. The baseline every speed figure is a ratio to. True if it found a pose.
bool prototypeSolve(const cv::Mat& gray, const CameraModel& camera);

}  // namespace edgetrack
