// SPDX-License-Identifier: Apache-2.0
// A small exact CPU renderer of AprilTags (libapriltag's bit layout), for the tracker tests.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "common/camera_model.h"
#include "common/pose.h"
#include "common/tag_layout.h"

namespace edgetrack::test {

/// One tag in a scene, in the tag frame of tag_layout.h.
struct SceneTag {
  TagFamily family = TagFamily::kTag36h11;
  int id = 0;
  double sizeM = 0.05;
  double paperM = 0.07;  ///< the white square it is printed on, centred on it
  Pose tagToCamera;
};

struct TagImageOptions {
  int supersample = 16;  ///< samples per pixel side where a pixel straddles an edge
  uint8_t black = 30;
  uint8_t white = 220;
  uint8_t background = 120;
  double noiseSigma = 0;  ///< Gaussian noise, grey levels
  uint64_t seed = 1;
};

/// Renders `tags` seen by `camera` (pinhole: its distortion must be zero) into a camera-sized
/// CV_8UC1 image. Pixel centres at integer coordinates (OpenCV's convention); each pixel is the
/// mean over its square footprint, supersampled where it is not uniform (and everywhere on tags
/// whose cells are under 3 px). Tags are seen only from their printed side (-z); the nearest
/// wins where they overlap. The pattern is libapriltag's apriltag_to_image() layout, its
/// width_at_border square spanning sizeM.
cv::Mat renderTags(const std::vector<SceneTag>& tags, const CameraModel& camera,
                   const TagImageOptions& options = {});

/// The tags of `layout` placed at `objectToCamera` (faces turned away are culled by the
/// renderer; on a cube whose faces are the papers, that is the body's occlusion).
std::vector<SceneTag> layoutScene(const TagLayout& layout, const Pose& objectToCamera);

/// A tag's centre on the optical axis at distanceM, tilted as orientationFromRollPitchYaw says.
Pose tagPoseFacing(double distanceM, const RollPitchYaw& angles);

}  // namespace edgetrack::test
