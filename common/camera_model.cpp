// SPDX-License-Identifier: Apache-2.0
// Pinhole camera intrinsics with OpenCV's distortion model, shared by the renderer and the tracker.
#include "common/camera_model.h"

#include <cmath>
#include <numbers>

#include <fmt/format.h>

namespace edgetrack {

CameraModel CameraModel::fromVerticalFov(int width, int height, double verticalFovDeg) {
  CameraModel m;
  m.width = width;
  m.height = height;
  m.fy = 0.5 * height / std::tan(0.5 * verticalFovDeg * std::numbers::pi / 180.0);
  m.fx = m.fy;
  m.cx = 0.5 * (width - 1);
  m.cy = 0.5 * (height - 1);
  return m;
}

std::string CameraModel::validate() const {
  if (width <= 0 || width > 16384)
    return fmt::format("image_width must be in 1..16384, got {}", width);
  if (height <= 0 || height > 16384)
    return fmt::format("image_height must be in 1..16384, got {}", height);
  const auto checkPositive = [](const char* name, double v) -> std::string {
    if (!std::isfinite(v) || v <= 0)
      return fmt::format("{} must be a finite number > 0, got {}", name, v);
    return {};
  };
  if (auto e = checkPositive("fx", fx); !e.empty()) return e;
  if (auto e = checkPositive("fy", fy); !e.empty()) return e;
  if (!std::isfinite(cx) || cx < 0 || cx > width - 1)
    return fmt::format("cx must lie inside the image (0..{}), got {}", width - 1, cx);
  if (!std::isfinite(cy) || cy < 0 || cy > height - 1)
    return fmt::format("cy must lie inside the image (0..{}), got {}", height - 1, cy);
  for (std::size_t i = 0; i < distortion.size(); ++i) {
    if (!std::isfinite(distortion[i]))
      return fmt::format("distortion coefficient {} must be finite, got {}", i, distortion[i]);
  }
  return {};
}

bool CameraModel::hasDistortion() const {
  for (double d : distortion) {
    if (d != 0) return true;
  }
  return false;
}

}  // namespace edgetrack
