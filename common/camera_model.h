// SPDX-License-Identifier: Apache-2.0
// Pinhole camera intrinsics with OpenCV's distortion model, shared by the renderer and the tracker.
#pragma once

#include <array>
#include <string>

namespace edgetrack {

/// Intrinsics in OpenCV's conventions: pixel centres at integer coordinates, so the centre of a
/// W x H image is ((W-1)/2, (H-1)/2); distortion (k1, k2, p1, p2, k3).
struct CameraModel {
  int width = 0;   ///< pixels
  int height = 0;  ///< pixels
  double fx = 0;   ///< pixels
  double fy = 0;   ///< pixels
  double cx = 0;   ///< pixels
  double cy = 0;   ///< pixels
  std::array<double, 5> distortion{};

  /// The prototype's camera (Unity's default): square pixels, principal point at the centre.
  static CameraModel fromVerticalFov(int width, int height, double verticalFovDeg);
  /// Empty if usable, else a message naming the first bad field ("fx must be > 0, got -1").
  std::string validate() const;
  bool hasDistortion() const;
};

}  // namespace edgetrack
