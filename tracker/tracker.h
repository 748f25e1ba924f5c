// SPDX-License-Identifier: Apache-2.0
// Runs every configured target's detector on each frame and collects the observations.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "capture/frame.h"
#include "common/camera_model.h"
#include "tracker/observation.h"
#include "tracker/target_tracker.h"

namespace edgetrack {

/// Owns the camera calibration and the target detectors; turns one FrameView into one
/// TrackResult. Not thread-safe; call from the frame loop only.
class Tracker {
 public:
  /// Takes ownership of `targets` (1..kMaxTargets, non-null, distinct ids). Returns nullptr and
  /// sets *error (if non-null) when the camera fails validate() or the targets are unusable.
  static std::unique_ptr<Tracker> create(const CameraModel& camera,
                                         std::vector<std::unique_ptr<TargetTracker>> targets,
                                         std::string* error);

  /// Looks for every target in `frame` (borrowed for the call; GRAY8 is used in place, RGB8 and
  /// YUYV are converted to luma in a buffer allocated by create()). Always sets out.count to the
  /// number of targets and fills out.targets[0..count) in the order given to create(). Returns 0,
  /// or a negative errno with every observation found=false:
  ///  -EINVAL   invalid view (null data, stride or size too small): a corrupt frame
  ///  -EDOM     the frame size differs from the calibration (flag kCalibrationMismatch: never a
  ///            pose from the wrong intrinsics)
  ///  -ENOTSUP  kMjpeg (not decoded yet)
  int process(const FrameView& frame, TrackResult& out);

  const CameraModel& camera() const { return camera_; }
  std::size_t targetCount() const { return targets_.size(); }
  /// Forgets state carried between frames in every target.
  void reset();

 private:
  Tracker(const CameraModel& camera, std::vector<std::unique_ptr<TargetTracker>> targets);
  void fillNotFound(TrackResult& out, uint32_t flags) const;

  CameraModel camera_;
  std::vector<std::unique_ptr<TargetTracker>> targets_;
  cv::Mat luma_;           ///< camera-sized conversion buffer for non-gray formats
  uint64_t frameSeq_ = 0;  ///< counts process() calls, for TargetTracker::beginFrame
};

}  // namespace edgetrack
