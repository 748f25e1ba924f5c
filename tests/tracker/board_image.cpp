// SPDX-License-Identifier: Apache-2.0
// Board images for the tracker tests: the synthetic camera's exact renderer, or a CPU fallback.
#include "board_image.h"

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

#include "sim_source/renderer.h"

namespace edgetrack::test {
namespace {

constexpr int kBehindCamera = -2;
constexpr int kBackground = -1;

// Board-plane geometry shared by the per-corner labelling and the supersampling.
// Plain arrays rather than Eigen in the per-sample loop: unoptimised (sanitizer) builds of Eigen
// are too slow for millions of samples per image.
struct Plane {
  double m[3][3];  // normalised image point -> board plane: inverse of [r1 r2 t], row-major
  double squareM;
  int nx;
  int ny;

  // Region of a normalised image point: a cell index (squares and the margin ring are cells
  // -1..n+1 on each axis, all convex) or background / behind the camera.
  int label(double xn, double yn) const {
    const double qx = m[0][0] * xn + m[0][1] * yn + m[0][2];
    const double qy = m[1][0] * xn + m[1][1] * yn + m[1][2];
    const double qz = m[2][0] * xn + m[2][1] * yn + m[2][2];
    // The ray's depth to the plane is 1 / qz: only positive depths see the board.
    if (!(qz > 0)) return kBehindCamera;
    const double ci = std::floor(qx / qz / squareM) + 1;
    const double cj = std::floor(qy / qz / squareM) + 1;
    if (ci < -1 || ci > nx + 1 || cj < -1 || cj > ny + 1) return kBackground;
    return static_cast<int>(ci + 2) + 1000 * static_cast<int>(cj + 2);
  }
};

double colourOf(int label, const Plane& plane, const BoardImageOptions& options) {
  if (label < 0) return options.background;
  const int ci = label % 1000 - 2;
  const int cj = label / 1000 - 2;
  if (ci < 0 || ci > plane.nx || cj < 0 || cj > plane.ny) return options.white;  // margin
  return (ci + cj) % 2 == 0 ? options.black : options.white;
}

// The 8x8 supersampling below quantises an axis-aligned edge to 1/8 px; at 0.3 m that alone is
// ~1 degree of tilt on a board facing the camera. The GL renderer filters every edge exactly, so it
// draws whatever it can (no distortion), with lighting set to reproduce the options' grey levels.
cv::Mat renderWithGl(const BoardSpec& board, const Pose& boardToCamera, const CameraModel& camera,
                     const BoardImageOptions& options) {
  static std::unique_ptr<Renderer> renderer;
  static CameraModel rendererCamera;
  const auto same = [](const CameraModel& a, const CameraModel& b) {
    return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
           a.cx == b.cx && a.cy == b.cy;
  };
  if (!renderer || !same(rendererCamera, camera)) {
    std::string error;
    renderer = Renderer::create(camera, &error);
    if (!renderer) throw std::runtime_error("board image: " + error);
    rendererCamera = camera;
  }
  Scene scene;
  scene.count = 1;
  scene.targets[0].id = 1;
  scene.targets[0].board.squaresX = board.innerCornersX + 1;
  scene.targets[0].board.squaresY = board.innerCornersY + 1;
  scene.targets[0].board.squareSizeM = board.squareSizeM;
  scene.targets[0].board.marginM = board.squareSizeM;
  scene.targets[0].pose = boardToCamera;
  const float bg = options.background / 255.0f;
  scene.background = Background::flat(bg, bg, bg);
  scene.light.ambient = 1.0;
  scene.light.diffuse = 0.0;
  scene.material.blackAlbedo = options.black / 255.0;
  scene.material.whiteAlbedo = options.white / 255.0;
  cv::Mat image(camera.height, camera.width, CV_8UC1);
  if (renderer->render(scene, PixelFormat::kGray8, image.data, static_cast<int>(image.step)) != 0) {
    throw std::runtime_error(std::string("board image: ") + renderer->lastError());
  }
  return image;
}

}  // namespace

cv::Mat renderBoard(const BoardSpec& board, const Pose& boardToCamera, const CameraModel& camera,
                    const BoardImageOptions& options) {
  if (!camera.hasDistortion()) return renderWithGl(board, boardToCamera, camera, options);
  const int w = camera.width;
  const int h = camera.height;
  const Eigen::Matrix3d r = boardToCamera.orientation.normalized().toRotationMatrix();
  Eigen::Matrix3d hn;
  hn.col(0) = r.col(0);
  hn.col(1) = r.col(1);
  hn.col(2) = boardToCamera.positionM;
  const Eigen::Matrix3d inverse = hn.inverse();
  Plane plane{{}, board.squareSizeM, board.innerCornersX, board.innerCornersY};
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) plane.m[row][col] = inverse(row, col);
  }

  // Normalised coordinates of every pixel corner (u - 0.5, v - 0.5); inside a pixel they are
  // interpolated, which is exact without distortion and far below the tests' tolerance with it.
  const int gw = w + 1;
  const int gh = h + 1;
  std::vector<cv::Point2d> grid(static_cast<std::size_t>(gw) * gh);
  for (int v = 0; v < gh; ++v) {
    for (int u = 0; u < gw; ++u) grid[static_cast<std::size_t>(v) * gw + u] = {u - 0.5, v - 0.5};
  }
  if (camera.hasDistortion()) {
    const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
    const cv::Matx<double, 5, 1> d(camera.distortion[0], camera.distortion[1], camera.distortion[2],
                                   camera.distortion[3], camera.distortion[4]);
    cv::undistortPoints(
        grid, grid, k, d, cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
  } else {
    for (auto& p : grid) p = {(p.x - camera.cx) / camera.fx, (p.y - camera.cy) / camera.fy};
  }
  std::vector<int> labels(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) labels[i] = plane.label(grid[i].x, grid[i].y);

  cv::Mat image(h, w, CV_8UC1);
  const int n = options.supersample;
  for (int v = 0; v < h; ++v) {
    auto* row = image.ptr<uint8_t>(v);
    for (int u = 0; u < w; ++u) {
      const std::size_t i00 = static_cast<std::size_t>(v) * gw + u;
      const std::size_t i10 = i00 + 1;
      const std::size_t i01 = i00 + gw;
      const std::size_t i11 = i01 + 1;
      const int l = labels[i00];
      double value;
      if (l >= kBackground && labels[i10] == l && labels[i01] == l && labels[i11] == l) {
        // All four corners in one convex cell: the whole pixel is in it.
        value = colourOf(l, plane, options);
      } else {
        double sum = 0;
        for (int sy = 0; sy < n; ++sy) {
          const double fy = (sy + 0.5) / n;
          for (int sx = 0; sx < n; ++sx) {
            const double fx = (sx + 0.5) / n;
            const cv::Point2d p = (1 - fx) * (1 - fy) * grid[i00] + fx * (1 - fy) * grid[i10] +
                                  (1 - fx) * fy * grid[i01] + fx * fy * grid[i11];
            sum += colourOf(plane.label(p.x, p.y), plane, options);
          }
        }
        value = sum / (n * n);
      }
      row[u] = static_cast<uint8_t>(std::lround(value));
    }
  }
  return image;
}

Pose boardPoseFacing(const BoardSpec& board, double distanceM, const RollPitchYaw& angles) {
  Pose pose;
  pose.orientation = orientationFromRollPitchYaw(angles);
  const Eigen::Vector3d centre(0.5 * (board.innerCornersX - 1) * board.squareSizeM,
                               0.5 * (board.innerCornersY - 1) * board.squareSizeM, 0.0);
  pose.positionM = Eigen::Vector3d(0, 0, distanceM) - pose.orientation * centre;
  return pose;
}

}  // namespace edgetrack::test
