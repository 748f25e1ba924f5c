// SPDX-License-Identifier: Apache-2.0
// A small exact CPU renderer of AprilTags (libapriltag's bit layout), for the tracker tests.
#include "tag_image.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "tracker/apriltag_family.h"

namespace edgetrack::test {
namespace {

constexpr int kNone = -1;

struct PlacedTag {
  double m[3][3];  // normalised image point -> tag plane (homogeneous), inverse of [r1 r2 t]
  double half;     // sizeM / 2
  double paperHalf;
  double cell;                 // sizeM / width_at_border
  int lo;                      // first cell index of the pattern (negative: outside the square)
  int cells;                   // pattern cells across
  std::vector<uint8_t> white;  // cells x cells, row-major from (lo, lo)
  bool visible;
  double cellPx;
  int x0, y0, x1, y1;  // pixel bounding box
};

// Label of the nearest tag surface hit by the ray through normalised (xn, yn): tag * 4096 +
// cell (+ 4095 for paper); kNone for background. `grey` gets its colour.
int sample(const std::vector<PlacedTag>& tags, double xn, double yn, const TagImageOptions& o,
           double& grey) {
  double nearest = 1e300;
  int label = kNone;
  grey = o.background;
  for (std::size_t i = 0; i < tags.size(); ++i) {
    const PlacedTag& t = tags[i];
    if (!t.visible) continue;
    const double qx = t.m[0][0] * xn + t.m[0][1] * yn + t.m[0][2];
    const double qy = t.m[1][0] * xn + t.m[1][1] * yn + t.m[1][2];
    const double qz = t.m[2][0] * xn + t.m[2][1] * yn + t.m[2][2];
    if (!(qz > 0)) continue;
    const double depth = 1 / qz;
    if (depth >= nearest) continue;
    const double x = qx / qz;
    const double y = qy / qz;
    if (std::abs(x) > t.paperHalf || std::abs(y) > t.paperHalf) continue;
    nearest = depth;
    const int cx = static_cast<int>(std::floor((x + t.half) / t.cell)) - t.lo;
    const int cy = static_cast<int>(std::floor((y + t.half) / t.cell)) - t.lo;
    if (cx >= 0 && cy >= 0 && cx < t.cells && cy < t.cells) {
      const bool w = t.white[static_cast<std::size_t>(cy * t.cells + cx)] != 0;
      grey = w ? o.white : o.black;
      label = static_cast<int>(i) * 4096 + cy * t.cells + cx;
    } else {
      grey = o.white;
      label = static_cast<int>(i) * 4096 + 4095;
    }
  }
  return label;
}

}  // namespace

cv::Mat renderTags(const std::vector<SceneTag>& tags, const CameraModel& camera,
                   const TagImageOptions& options) {
  if (camera.hasDistortion()) throw std::invalid_argument("renderTags: pinhole cameras only");
  std::vector<PlacedTag> placed(tags.size());
  for (std::size_t i = 0; i < tags.size(); ++i) {
    const SceneTag& s = tags[i];
    auto family = TagFamilyHandle::create(s.family);
    if (!family) throw std::invalid_argument("renderTags: unknown family");
    PlacedTag& p = placed[i];
    const Eigen::Matrix3d r = s.tagToCamera.orientation.toRotationMatrix();
    const Eigen::Vector3d t = s.tagToCamera.positionM;
    Eigen::Matrix3d h;
    h.col(0) = r.col(0);
    h.col(1) = r.col(1);
    h.col(2) = t;
    const Eigen::Matrix3d inv = h.inverse();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) p.m[a][b] = inv(a, b);
    // Seen from the printed side only: the camera centre has z < 0 in the tag frame.
    p.visible = (-(r.transpose() * t)).z() < 0;
    const int wab = family->widthAtBorder();
    const int start = (family->totalWidth() - wab) / 2;
    p.half = s.sizeM / 2;
    p.paperHalf = s.paperM / 2;
    p.cell = s.sizeM / wab;
    p.lo = -start;
    p.cells = family->totalWidth();
    p.white.resize(static_cast<std::size_t>(p.cells * p.cells));
    for (int cy = 0; cy < p.cells; ++cy)
      for (int cx = 0; cx < p.cells; ++cx)
        p.white[static_cast<std::size_t>(cy * p.cells + cx)] =
            family->cellWhite(s.id, cx + p.lo, cy + p.lo) ? 1 : 0;
    // Pixel bounding box of the paper (all corners in front, else the whole image).
    p.x0 = 0;
    p.y0 = 0;
    p.x1 = camera.width - 1;
    p.y1 = camera.height - 1;
    double minX = 1e300, minY = 1e300, maxX = -1e300, maxY = -1e300;
    bool front = true;
    for (int k = 0; k < 4; ++k) {
      const double px = (k == 0 || k == 3) ? -p.paperHalf : p.paperHalf;
      const double py = (k < 2) ? -p.paperHalf : p.paperHalf;
      const Eigen::Vector3d c = r * Eigen::Vector3d(px, py, 0) + t;
      if (!(c.z() > 1e-9)) {
        front = false;
        break;
      }
      const double u = camera.fx * c.x() / c.z() + camera.cx;
      const double v = camera.fy * c.y() / c.z() + camera.cy;
      minX = std::min(minX, u);
      maxX = std::max(maxX, u);
      minY = std::min(minY, v);
      maxY = std::max(maxY, v);
    }
    if (front) {
      p.x0 = std::clamp(static_cast<int>(std::floor(minX)) - 1, 0, camera.width - 1);
      p.x1 = std::clamp(static_cast<int>(std::ceil(maxX)) + 1, 0, camera.width - 1);
      p.y0 = std::clamp(static_cast<int>(std::floor(minY)) - 1, 0, camera.height - 1);
      p.y1 = std::clamp(static_cast<int>(std::ceil(maxY)) + 1, 0, camera.height - 1);
      if (maxX < 0 || maxY < 0 || minX > camera.width || minY > camera.height) p.visible = false;
    }
    const double depth = t.z() > 0 ? t.z() : 1.0;
    p.cellPx = camera.fx * p.cell / depth;
  }
  cv::Mat image(camera.height, camera.width, CV_8UC1, cv::Scalar(options.background));
  const int n = std::max(1, options.supersample);
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      bool any = false;
      bool fine = false;
      for (const PlacedTag& p : placed) {
        if (p.visible && u >= p.x0 && u <= p.x1 && v >= p.y0 && v <= p.y1) {
          any = true;
          if (p.cellPx < 3) fine = true;
        }
      }
      if (!any) continue;
      double grey = 0;
      if (!fine) {
        // Uniform when the four corners and the centre share one label.
        double g[5];
        int l[5];
        const double du[5] = {-0.5, 0.5, -0.5, 0.5, 0};
        const double dv[5] = {-0.5, -0.5, 0.5, 0.5, 0};
        for (int k = 0; k < 5; ++k) {
          l[k] = sample(placed, (u + du[k] - camera.cx) / camera.fx,
                        (v + dv[k] - camera.cy) / camera.fy, options, g[k]);
        }
        if (l[0] == l[1] && l[0] == l[2] && l[0] == l[3] && l[0] == l[4]) {
          image.at<uint8_t>(v, u) = static_cast<uint8_t>(std::lround(g[4]));
          continue;
        }
      }
      double sum = 0;
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const double su = u - 0.5 + (i + 0.5) / n;
          const double sv = v - 0.5 + (j + 0.5) / n;
          sample(placed, (su - camera.cx) / camera.fx, (sv - camera.cy) / camera.fy, options, grey);
          sum += grey;
        }
      }
      image.at<uint8_t>(v, u) = static_cast<uint8_t>(std::lround(sum / (n * n)));
    }
  }
  if (options.noiseSigma > 0) {
    cv::Mat noise(image.size(), CV_32F);
    cv::RNG rng(options.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0, options.noiseSigma);
    cv::Mat f;
    image.convertTo(f, CV_32F);
    f += noise;
    f.convertTo(image, CV_8U);  // saturates
  }
  return image;
}

std::vector<SceneTag> layoutScene(const TagLayout& layout, const Pose& objectToCamera) {
  std::vector<SceneTag> out;
  for (const BundleTag& t : layout.tags) {
    SceneTag s;
    s.family = layout.family;
    s.id = t.tagId;
    s.sizeM = t.sizeM;
    s.paperM = t.paperM;
    s.tagToCamera = Pose::fromIsometry(objectToCamera.isometry() * t.tagToObject.isometry());
    out.push_back(s);
  }
  return out;
}

Pose tagPoseFacing(double distanceM, const RollPitchYaw& angles) {
  Pose p;
  p.orientation = orientationFromRollPitchYaw(angles);
  p.positionM = Eigen::Vector3d(0, 0, distanceM);
  return p;
}

}  // namespace edgetrack::test
