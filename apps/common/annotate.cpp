// SPDX-License-Identifier: Apache-2.0
// Draws what the tracker saw on a picture: corners, axes, tag outlines and a line of text.
#include "apps/common/annotate.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "tracker/distortion.h"

namespace edgetrack {
namespace {

std::array<Eigen::Vector3d, 4> tagSquare(double sizeM) {
  const double h = sizeM / 2;
  // libapriltag's corner order (tracker/apriltag_internal.h's tagCorner).
  return {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0),
          Eigen::Vector3d(-h, -h, 0)};
}

cv::Point toPoint(const Eigen::Vector2d& p, double scale) {
  // Pixel centres at integer coordinates on both images: scale about the (-0.5, -0.5) corner.
  return {static_cast<int>(std::lround((p.x() + 0.5) * scale - 0.5)),
          static_cast<int>(std::lround((p.y() + 0.5) * scale - 0.5))};
}

const char* kindName(TargetKind kind) {
  switch (kind) {
    case TargetKind::kCheckerboard:
      return "board";
    case TargetKind::kAprilTag:
      return "tag";
    case TargetKind::kTagBundle:
      return "object";
  }
  return "target";
}

}  // namespace

std::vector<AnnotationTarget> annotationTargets(const DaemonConfig& config) {
  std::vector<AnnotationTarget> out;
  for (const TargetConfig& t : config.targets) {
    AnnotationTarget a;
    a.id = t.id;
    if (t.kind == "checkerboard") {
      a.kind = TargetKind::kCheckerboard;
      for (int j = 0; j < t.innerCornersY; ++j) {
        for (int i = 0; i < t.innerCornersX; ++i) {
          a.corners.emplace_back(i * t.squareSizeM, j * t.squareSizeM, 0.0);
        }
      }
      a.axisLengthM = 3 * t.squareSizeM;
    } else if (t.kind == "apriltag") {
      a.kind = TargetKind::kAprilTag;
      a.tagOutlines.push_back(tagSquare(t.tagSizeM));
      a.tagOutlineIds.push_back(t.tagId);
      a.axisLengthM = 0.5 * t.tagSizeM;
    } else {
      a.kind = TargetKind::kTagBundle;
      double largest = 0;
      for (const BundleTag& tag : t.layout.tags) {
        std::array<Eigen::Vector3d, 4> square = tagSquare(tag.sizeM);
        const Eigen::Isometry3d toObject = tag.tagToObject.isometry();
        for (Eigen::Vector3d& p : square) p = toObject * p;
        a.tagOutlines.push_back(square);
        a.tagOutlineIds.push_back(tag.tagId);
        largest = std::max(largest, tag.sizeM);
      }
      a.axisLengthM = largest > 0 ? 0.75 * largest : 0.02;
    }
    out.push_back(std::move(a));
  }
  return out;
}

const char* notFoundReason(uint32_t flags) {
  if (flags & obsflags::kCalibrationMismatch) return "frame size differs from the calibration";
  if (flags & obsflags::kHighReprojection) return "reprojection error too high";
  if (flags & obsflags::kSearchPending) return "full search still running";
  return "not in view";
}

std::string captionOf(const TargetObservation& obs) {
  if (!obs.found) {
    return fmt::format("{} {}: not found ({})", kindName(obs.kind), obs.targetId,
                       notFoundReason(obs.flags));
  }
  return fmt::format("{} {}: {:.1f} mm, reprojection {:.3f} px, {} corners{}", kindName(obs.kind),
                     obs.targetId, obs.pose.positionM.norm() * 1e3, obs.reprojectionErrorPx,
                     obs.cornerCount, (obs.flags & obsflags::kTracked) ? ", tracked" : "");
}

bool projectPoint(const CameraModel& camera, const Pose& pose, const Eigen::Vector3d& pointTarget,
                  Eigen::Vector2d* pixel) {
  const Eigen::Vector3d c = pose.orientation * pointTarget + pose.positionM;
  if (!(c.z() > 1e-6) || !c.allFinite()) return false;
  *pixel = distortToPixel(camera, Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()));
  return pixel->allFinite() && std::abs(pixel->x()) < 1e6 && std::abs(pixel->y()) < 1e6;
}

void annotateImage(cv::Mat& bgr, double scale, const CameraModel& camera, const TrackResult& result,
                   const std::vector<AnnotationTarget>& targets) {
  const int thickness = std::max(1, static_cast<int>(std::lround(2 * scale)));
  const double fontScale = std::max(0.4, 0.5 * bgr.rows / 360.0 * 0.6);
  const int lineHeight = static_cast<int>(std::lround(28 * fontScale)) + 4;
  const int radius = std::max(2, static_cast<int>(std::lround(3 * scale)));
  const cv::Scalar kCorner(0, 255, 255);  // BGR: yellow
  const cv::Scalar kOutline(255, 0, 255);
  int textLine = 0;
  for (uint32_t k = 0; k < result.count && k < result.targets.size(); ++k) {
    const TargetObservation& obs = result.targets[k];
    const auto target =
        std::find_if(targets.begin(), targets.end(),
                     [&](const AnnotationTarget& a) { return a.id == obs.targetId; });
    if (obs.found && target != targets.end()) {
      Eigen::Vector2d px;
      for (const Eigen::Vector3d& p : target->corners) {
        if (projectPoint(camera, obs.pose, p, &px)) {
          cv::circle(bgr, toPoint(px, scale), radius, kCorner, 1, cv::LINE_AA);
        }
      }
      for (std::size_t t = 0; t < target->tagOutlines.size(); ++t) {
        std::array<cv::Point, 4> q;
        bool all = true;
        for (int c = 0; c < 4; ++c) {
          all = all && projectPoint(camera, obs.pose, target->tagOutlines[t][c], &px);
          q[c] = toPoint(px, scale);
        }
        // A bundle's tags the pose did not use may face away: outline only the ones it used.
        const int tagId = target->tagOutlineIds[t];
        const bool used = obs.kind != TargetKind::kTagBundle ||
                          std::find(obs.tagIds.begin(), obs.tagIds.begin() + obs.tagCount, tagId) !=
                              obs.tagIds.begin() + obs.tagCount;
        if (!all || !used) continue;
        for (int c = 0; c < 4; ++c) {
          cv::line(bgr, q[c], q[(c + 1) % 4], kOutline, thickness, cv::LINE_AA);
        }
        const cv::Point centre((q[0].x + q[2].x) / 2, (q[0].y + q[2].y) / 2);
        cv::putText(bgr, fmt::format("{}", tagId), centre, cv::FONT_HERSHEY_SIMPLEX, fontScale,
                    kOutline, thickness, cv::LINE_AA);
      }
      Eigen::Vector2d origin;
      if (projectPoint(camera, obs.pose, Eigen::Vector3d::Zero(), &origin)) {
        const cv::Scalar colours[3] = {{0, 0, 255}, {0, 200, 0}, {255, 64, 0}};
        for (int axis = 0; axis < 3; ++axis) {
          Eigen::Vector3d end = Eigen::Vector3d::Zero();
          end[axis] = target->axisLengthM;
          if (projectPoint(camera, obs.pose, end, &px)) {
            cv::line(bgr, toPoint(origin, scale), toPoint(px, scale), colours[axis], thickness + 1,
                     cv::LINE_AA);
          }
        }
        cv::circle(bgr, toPoint(origin, scale), radius + 1, cv::Scalar(255, 255, 255), -1,
                   cv::LINE_AA);
      }
    }
    // Text with a dark outline, readable on light and dark pixels alike.
    const std::string caption = captionOf(obs);
    const cv::Point at(8, lineHeight * (++textLine));
    cv::putText(bgr, caption, at, cv::FONT_HERSHEY_SIMPLEX, fontScale, cv::Scalar(0, 0, 0),
                thickness + 2, cv::LINE_AA);
    cv::putText(bgr, caption, at, cv::FONT_HERSHEY_SIMPLEX, fontScale,
                obs.found ? cv::Scalar(80, 255, 80) : cv::Scalar(80, 80, 255), thickness,
                cv::LINE_AA);
  }
}

}  // namespace edgetrack
