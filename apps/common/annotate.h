// SPDX-License-Identifier: Apache-2.0
// Draws what the tracker saw on a picture: corners, axes, tag outlines and a line of text.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "apps/common/config.h"
#include "common/camera_model.h"
#include "tracker/observation.h"

namespace edgetrack {

/// The geometry of one configured target, in its own frame (metres), for drawing.
struct AnnotationTarget {
  uint16_t id = 0;
  TargetKind kind = TargetKind::kCheckerboard;
  /// Checkerboard: the inner corners, index j * innerCornersX + i (board.h's order).
  std::vector<Eigen::Vector3d> corners;
  /// AprilTags: each tag's four corners (tagCorner order), one entry per tag, with its id.
  std::vector<std::array<Eigen::Vector3d, 4>> tagOutlines;
  std::vector<int> tagOutlineIds;
  double axisLengthM = 0.01;  ///< length of the drawn x/y/z axes
};

/// The drawing geometry of every target of `config`, in its order. Allocates: set-up time only.
std::vector<AnnotationTarget> annotationTargets(const DaemonConfig& config);

/// Why a target was not found, from its observation's flags: "calibration mismatch",
/// "reprojection error too high", "search pending", else "not in view".
const char* notFoundReason(uint32_t flags);

/// The caption of one observation: "target 7: 262.1 mm, reprojection 0.003 px" or "target 7: not
/// found (not in view)".
std::string captionOf(const TargetObservation& obs);

/// Draws on `bgr` (CV_8UC3, the camera's image scaled by `scale`: 1 for the full frame, 0.5 for
/// one of half the size) each observation of `result` with its target in `targets` (matched by
/// id): for a found target, its corners (boards) or outlines and ids (tags) and its origin and
/// x (red), y (green), z (blue) axes, projected through `camera` with the found pose; for every
/// target a caption line at the top left. Allocates (OpenCV's drawing): not for the frame path.
void annotateImage(cv::Mat& bgr, double scale, const CameraModel& camera, const TrackResult& result,
                   const std::vector<AnnotationTarget>& targets);

/// The pixel (full camera resolution) of `pointTarget` (target frame, metres) under `pose`; false
/// when it lies behind the camera.
bool projectPoint(const CameraModel& camera, const Pose& pose, const Eigen::Vector3d& pointTarget,
                  Eigen::Vector2d* pixel);

}  // namespace edgetrack
