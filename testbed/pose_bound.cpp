// SPDX-License-Identifier: Apache-2.0
// The Cramer-Rao bound on a board's pose from one frame's pixels: the best any estimator can do.
#include "testbed/pose_bound.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "tracker/distortion.h"

namespace edgetrack::testbed {

PoseBound boardPoseBound(const float* mean, const double* variance, const CameraModel& camera,
                         const CheckerboardPattern& board, const Pose& truth,
                         const uint8_t* observed) {
  PoseBound out;
  if (mean == nullptr || variance == nullptr || checkerboardProblem(board) != nullptr) return out;
  const int width = camera.width;
  const int height = camera.height;
  const Eigen::Matrix3d r = truth.orientation.normalized().toRotationMatrix();
  const Eigen::Vector3d& t = truth.positionM;
  const Eigen::Vector3d normal = r.col(2);
  const double s = board.squareSizeM;
  const double keep = 0.5 * board.marginM;
  const double x0 = -s - keep;
  const double x1 = (board.squaresX - 1) * s + keep;
  const double y0 = -s - keep;
  const double y1 = (board.squaresY - 1) * s + keep;

  // The pixels to visit: the bounding box of the region's image (sampled along its outline and
  // across it, which bounds it under any distortion the renderer accepts), plus the blur.
  double umin = width, umax = -1, vmin = height, vmax = -1;
  constexpr int kGrid = 16;
  for (int j = 0; j <= kGrid; ++j) {
    for (int i = 0; i <= kGrid; ++i) {
      const Eigen::Vector3d p =
          r * Eigen::Vector3d(x0 + (x1 - x0) * i / kGrid, y0 + (y1 - y0) * j / kGrid, 0) + t;
      if (!(p.z() > 0)) return out;  // part of the board behind the camera: not this tool's case
      const Eigen::Vector2d px = distortToPixel(camera, p.head<2>() / p.z());
      umin = std::min(umin, px.x());
      umax = std::max(umax, px.x());
      vmin = std::min(vmin, px.y());
      vmax = std::max(vmax, px.y());
    }
  }
  constexpr int kBorder = 3;
  constexpr int kSpread = 8;  // blur and the gradient's reach, pixels
  const int ua = std::max(kBorder, static_cast<int>(std::floor(umin)) - kSpread);
  const int ub = std::min(width - 1 - kBorder, static_cast<int>(std::ceil(umax)) + kSpread);
  const int va = std::max(kBorder, static_cast<int>(std::floor(vmin)) - kSpread);
  const int vb = std::min(height - 1 - kBorder, static_cast<int>(std::ceil(vmax)) + kSpread);

  const auto at = [&](int u, int v) {
    return static_cast<double>(mean[static_cast<std::size_t>(v) * width + u]);
  };
  Eigen::Matrix<double, 6, 6> f = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  for (int v = va; v <= vb; ++v) {
    for (int u = ua; u <= ub; ++u) {
      // Five-point central differences: exact to fourth order, so a blurred edge's slope is right.
      const double gu = (-at(u + 2, v) + 8 * at(u + 1, v) - 8 * at(u - 1, v) + at(u - 2, v)) / 12;
      const double gv = (-at(u, v + 2) + 8 * at(u, v + 1) - 8 * at(u, v - 1) + at(u, v - 2)) / 12;
      if (gu == 0 && gv == 0) continue;
      // The board point this pixel sees.
      const Eigen::Vector2d ph = pinholePixel(camera, Eigen::Vector2d(u, v));
      const Eigen::Vector3d ray((ph.x() - camera.cx) / camera.fx, (ph.y() - camera.cy) / camera.fy,
                                1.0);
      const double along = normal.dot(ray);
      if (along == 0) continue;
      const double depth = normal.dot(t) / along;
      if (!(depth > 0)) continue;
      const Eigen::Vector3d xc = depth * ray;
      const Eigen::Vector3d xb = r.transpose() * (xc - t);
      if (xb.x() < x0 || xb.x() > x1 || xb.y() < y0 || xb.y() > y1) continue;
      // d pixel / d point, by differences of the lens model (smooth: 1e-7 of the distance).
      const Eigen::Vector2d p0 = distortToPixel(camera, xc.head<2>() / xc.z());
      Eigen::Matrix<double, 2, 3> dp;
      const double h = 1e-7 * xc.norm();
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d x = xc;
        x[k] += h;
        dp.col(k) = (distortToPixel(camera, x.head<2>() / x.z()) - p0) / h;
      }
      // The point moves by dt + w x (x - t): d point / d (t, w) = [I, -[x - t]_x].
      const Eigen::Vector3d a = xc - t;
      Eigen::Matrix<double, 3, 6> dx;
      dx.leftCols<3>().setIdentity();
      dx.rightCols<3>() << 0, a.z(), -a.y(), -a.z(), 0, a.x(), a.y(), -a.x(), 0;
      // The pattern moves with the board: I'(p) = I(p - dp), so dI = -grad . dp.
      const Eigen::Matrix<double, 1, 6> j = -(Eigen::RowVector2d(gu, gv) * dp * dx);
      const double var = variance[static_cast<std::size_t>(v) * width + u];
      if (!(var > 0)) continue;
      f += j.transpose() * j / var;
      if (observed != nullptr) {
        const std::size_t i = static_cast<std::size_t>(v) * width + u;
        g += j.transpose() * ((observed[i] - static_cast<double>(mean[i])) / var);
      }
      ++out.pixels;
    }
  }
  out.information = f;
  const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(f);
  if (out.pixels < 12 || !lu.isInvertible()) return out;
  out.covariance = lu.inverse();
  out.step = out.covariance * g;
  out.valid = out.covariance.allFinite();
  return out;
}

PositionBoundMm positionBoundMm(const Eigen::Matrix3d& c, const Eigen::Vector3d& originM) {
  PositionBoundMm b;
  b.x = std::sqrt(std::max(0.0, c(0, 0))) * 1e3;
  b.y = std::sqrt(std::max(0.0, c(1, 1))) * 1e3;
  b.z = std::sqrt(std::max(0.0, c(2, 2))) * 1e3;
  const double n = originM.norm();
  if (n > 0) {
    const Eigen::Vector3d sight = originM / n;
    b.range = std::sqrt(std::max(0.0, static_cast<double>(sight.transpose() * c * sight))) * 1e3;
  }
  return b;
}

}  // namespace edgetrack::testbed
