// SPDX-License-Identifier: Apache-2.0
// Builds a configured pipeline's parts: the frame source and the tracker with its targets.
#pragma once

#include <memory>
#include <string>

#include "apps/common/config.h"
#include "capture/frame_source.h"
#include "capture/supervised_source.h"
#include "common/camera_model.h"
#include "tracker/apriltag.h"
#include "tracker/tracker.h"

namespace edgetrack {

struct PipelineParts {
  CameraModel
      camera;  ///< what the tracker uses: the calibration file's, or the renderer's exact one
  /// Cameras (v4l2, libcamera) come wrapped in a SupervisedSource, which reopens a lost camera
  /// and says in its counters whether the camera is there.
  std::unique_ptr<FrameSource> source;
  std::unique_ptr<Tracker> tracker;
  /// One per tag family in use, shared with the tag targets inside `tracker`: the daemon reads
  /// their counters and the tag ids seen without a configured size from here.
  std::vector<std::shared_ptr<AprilTagDetector>> tagDetectors;
};

/// Everything a configuration names that can be checked before streaming (the calibration file,
/// the targets) is checked here; errors name the file and field. The source is created, not
/// started.
std::unique_ptr<PipelineParts> buildPipelineParts(const DaemonConfig& config, std::string* error);

/// The detectors of the configured targets, in the configuration's order, appended to `targets`;
/// tag targets share one AprilTagDetector per family, appended to `tagDetectors`. The daemon's
/// settings apply (bounded full search, [apriltag]); with `stillImages` every frame is taken as
/// an unrelated picture: no tracking between frames and no time budget (edgetrack pose). False
/// with *error naming the target.
bool makeTargetTrackers(const DaemonConfig& config,
                        std::vector<std::unique_ptr<TargetTracker>>& targets,
                        std::vector<std::shared_ptr<AprilTagDetector>>& tagDetectors,
                        std::string* error, bool stillImages = false);

/// The synthetic camera's intrinsics as configured.
CameraModel simCamera(const SimSourceConfig& sim);

}  // namespace edgetrack
