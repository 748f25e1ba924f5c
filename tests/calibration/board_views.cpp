// SPDX-License-Identifier: Apache-2.0
// Rendered views of one board for the calibration tests: the synthetic camera's exact renderer.
#include "board_views.h"

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>

#include <opencv2/core.hpp>

#include "sim_source/renderer.h"

namespace edgetrack::test {
namespace {

Renderer& rendererFor(const CameraModel& camera) {
  using Key = std::tuple<int, int, double, double, double, double>;
  static std::map<Key, std::unique_ptr<Renderer>> renderers;
  const Key key{camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy};
  auto& r = renderers[key];
  if (!r) {
    std::string error;
    r = Renderer::create(camera, &error);
    if (!r) throw std::runtime_error("renderer: " + error);
  }
  return *r;
}

Eigen::Matrix3d frameWithZ(const Eigen::Vector3d& z) {
  const Eigen::Vector3d zn = z.normalized();
  Eigen::Vector3d y = Eigen::Vector3d::UnitY() - zn * zn.y();
  y.normalize();
  Eigen::Matrix3d r;
  r.col(0) = y.cross(zn);
  r.col(1) = y;
  r.col(2) = zn;
  return r;
}

}  // namespace

cv::Mat renderBoardView(const BoardSpec& board, const Pose& cameraFromTarget,
                        const CameraModel& camera, double noiseSigma, uint64_t seed) {
  Renderer& renderer = rendererFor(camera);
  Scene scene;
  scene.count = 1;
  SceneTarget& t = scene.targets[0];
  t.id = 1;
  t.board.squaresX = board.innerCornersX + 1;
  t.board.squaresY = board.innerCornersY + 1;
  t.board.squareSizeM = board.squareSizeM;
  t.board.marginM = board.squareSizeM;
  t.pose = cameraFromTarget;
  scene.background = Background::flat(110 / 255.0f, 110 / 255.0f, 110 / 255.0f);
  scene.light.ambient = 1.0;
  scene.light.diffuse = 0.0;
  scene.material.blackAlbedo = 30 / 255.0;
  scene.material.whiteAlbedo = 220 / 255.0;
  cv::Mat image(camera.height, camera.width, CV_8UC1);
  if (renderer.render(scene, PixelFormat::kGray8, image.data, static_cast<int>(image.step)) != 0)
    throw std::runtime_error(std::string("render: ") + renderer.lastError());
  if (noiseSigma > 0) {
    cv::RNG rng(seed);
    cv::Mat noise(image.size(), CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, noiseSigma);
    cv::Mat f;
    image.convertTo(f, CV_32F);
    f += noise;
    f.convertTo(image, CV_8U);  // rounds and saturates
  }
  return image;
}

Pose cameraLookingAt(const Eigen::Vector3d& positionM, const Eigen::Vector3d& lookAtM) {
  Pose p;
  p.orientation = Eigen::Quaterniond(frameWithZ(lookAtM - positionM));
  p.positionM = positionM;
  return p;
}

Pose boardFacing(const BoardSpec& board, const Eigen::Vector3d& centreM,
                 const Eigen::Vector3d& facing) {
  // The board's z points into it, away from whoever looks at its face.
  Pose p;
  p.orientation = Eigen::Quaterniond(frameWithZ(-facing));
  const Eigen::Vector3d centre(0.5 * (board.innerCornersX - 1) * board.squareSizeM,
                               0.5 * (board.innerCornersY - 1) * board.squareSizeM, 0.0);
  p.positionM = centreM - p.orientation * centre;
  return p;
}

}  // namespace edgetrack::test
