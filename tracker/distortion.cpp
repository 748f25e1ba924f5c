// SPDX-License-Identifier: Apache-2.0
// OpenCV's lens model (k1, k2, p1, p2, k3) for single points, without allocating.
//
// OpenCV has both directions (projectPoints, undistortPoints), but each call builds Mats and
// allocates; the tracking path calls these per corner per frame and must not allocate.
#include "tracker/distortion.h"

#include <cmath>

namespace edgetrack {
namespace {

Eigen::Vector2d applyModel(const CameraModel& c, double x, double y) {
  const double k1 = c.distortion[0], k2 = c.distortion[1], p1 = c.distortion[2],
               p2 = c.distortion[3], k3 = c.distortion[4];
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

}  // namespace

Eigen::Vector2d distortToPixel(const CameraModel& c, const Eigen::Vector2d& n) {
  const Eigen::Vector2d d = c.hasDistortion() ? applyModel(c, n.x(), n.y()) : n;
  return {c.fx * d.x() + c.cx, c.fy * d.y() + c.cy};
}

Eigen::Vector2d undistortFromPixel(const CameraModel& c, const Eigen::Vector2d& pixel) {
  const double xd = (pixel.x() - c.cx) / c.fx;
  const double yd = (pixel.y() - c.cy) / c.fy;
  if (!c.hasDistortion()) return {xd, yd};
  const double k1 = c.distortion[0], k2 = c.distortion[1], p1 = c.distortion[2],
               p2 = c.distortion[3], k3 = c.distortion[4];
  double x = xd, y = yd;
  // The same fixed-point iteration as OpenCV's cvUndistortPointsInternal.
  for (int i = 0; i < 50; ++i) {
    const double r2 = x * x + y * y;
    const double icdist = 1 / (1 + r2 * (k1 + r2 * (k2 + r2 * k3)));
    if (!(icdist > 0)) break;  // outside the model's valid range
    const double dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    const double nx = (xd - dx) * icdist;
    const double ny = (yd - dy) * icdist;
    const bool done = std::abs(nx - x) + std::abs(ny - y) < 1e-15;
    x = nx;
    y = ny;
    if (done) break;
  }
  return {x, y};
}

Eigen::Vector2d pinholePixel(const CameraModel& camera, const Eigen::Vector2d& pixel) {
  if (!camera.hasDistortion()) return pixel;
  const Eigen::Vector2d n = undistortFromPixel(camera, pixel);
  return {camera.fx * n.x() + camera.cx, camera.fy * n.y() + camera.cy};
}

Eigen::Vector2d lensPixel(const CameraModel& camera, const Eigen::Vector2d& pinhole) {
  if (!camera.hasDistortion()) return pinhole;
  return distortToPixel(
      camera, {(pinhole.x() - camera.cx) / camera.fx, (pinhole.y() - camera.cy) / camera.fy});
}

}  // namespace edgetrack
