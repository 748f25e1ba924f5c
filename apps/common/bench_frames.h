// SPDX-License-Identifier: Apache-2.0
// Pre-rendered frames of a moving board for the benchmark and the allocation test.
#pragma once

#include <string>
#include <vector>

#include "capture/memory_source.h"

namespace edgetrack {

/// `count` 1920x1080 GRAY8 frames of the prototype's board (9x6 inner corners, 5 mm, target id 1)
/// moving along a closed loop around `distanceM`: replayed in a circle, every step between frames
/// is a small motion, as from a camera at 30 Hz, so tracking never has to jump. Ground truth
/// attached. Empty on failure (no EGL), with *error set.
std::vector<MemorySource::Image> renderBoardLoop(int count, std::string* error,
                                                 double distanceM = 0.3);

/// One frame of the same camera with no board: the sky background only.
std::vector<MemorySource::Image> renderEmptyFrame(std::string* error);

}  // namespace edgetrack
