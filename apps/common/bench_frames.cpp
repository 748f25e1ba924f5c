// SPDX-License-Identifier: Apache-2.0
// Pre-rendered frames of a moving board for the benchmark and the allocation test.
#include "apps/common/bench_frames.h"

#include <cmath>
#include <numbers>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "sim_source/renderer.h"

namespace edgetrack {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::vector<MemorySource::Image> render(int count, bool withBoard, double distanceM,
                                        std::string* error) {
  const CameraModel camera = CameraModel::fromVerticalFov(1920, 1080, 60);
  auto renderer = Renderer::create(camera, error);
  if (!renderer) return {};
  std::vector<MemorySource::Image> images;
  for (int k = 0; k < count; ++k) {
    const double a = 2 * std::numbers::pi * k / count;
    Scene scene;
    scene.background = Background::sky();
    scene.count = withBoard ? 1 : 0;
    SceneTarget& t = scene.targets[0];
    t.id = 1;
    t.pose.orientation = orientationFromRollPitchYaw(
        {15 * std::sin(a) * kDeg, 12 * std::cos(a) * kDeg, 10 * std::sin(a) * kDeg});
    t.pose.positionM = Eigen::Vector3d(0.01 * std::cos(a), 0.01 * std::sin(a), distanceM) -
                       t.pose.orientation * checkerboardCentreM(t.board);
    MemorySource::Image im;
    im.width = camera.width;
    im.height = camera.height;
    im.strideBytes = camera.width;
    im.pixels.resize(static_cast<std::size_t>(camera.width) * camera.height);
    if (renderer->render(scene, PixelFormat::kGray8, im.pixels.data(), im.strideBytes) != 0) {
      if (error) *error = renderer->lastError();
      return {};
    }
    if (withBoard) {
      im.truth.count = 1;
      im.truth.targets[0].targetId = 1;
      im.truth.targets[0].pose = t.pose;
    }
    images.push_back(std::move(im));
  }
  return images;
}

}  // namespace

std::vector<MemorySource::Image> renderBoardLoop(int count, std::string* error, double distanceM) {
  return render(count, true, distanceM, error);
}

bool prototypeSolve(const cv::Mat& gray, const CameraModel& camera) {
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCorners(gray, cv::Size(9, 6), corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return false;
  }
  cv::cornerSubPix(gray, corners, cv::Size(11, 11), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::MAX_ITER, 30, 0.001));
  std::vector<cv::Point3f> object;
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 9; ++i) object.emplace_back(i * 0.005f, j * 0.005f, 0.0f);
  }
  const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  cv::Vec3d r, t;
  return cv::solvePnP(object, corners, k, cv::noArray(), r, t);
}

std::vector<MemorySource::Image> renderEmptyFrame(std::string* error) {
  return render(1, false, 0.3, error);
}

}  // namespace edgetrack
