// SPDX-License-Identifier: Apache-2.0
// The interface of one configured target's detector, as the Tracker drives it.
#pragma once

#include <cstdint>

#include <opencv2/core/mat.hpp>

#include "common/camera_model.h"
#include "tracker/observation.h"

namespace edgetrack {

/// Finds one target (one board, one tag) in a gray image. One thread calls it, once per frame.
class TargetTracker {
 public:
  virtual ~TargetTracker();

  /// The target id reported in every observation (and on the wire).
  virtual uint16_t id() const = 0;
  virtual TargetKind kind() const = 0;
  /// Looks for the target in `gray` (CV_8UC1, any stride; borrowed for the call only) taken with
  /// `camera`, whose size must match the image, and overwrites every field of `out`. Never
  /// throws: failures are found=false with flags saying why.
  virtual void process(const cv::Mat& gray, const CameraModel& camera, TargetObservation& out) = 0;
  /// Forgets any state carried between frames (tracking windows, previous pose).
  virtual void reset() = 0;
  /// Called by the Tracker on every target before any of them processes frame `frameSeq`
  /// (increasing by one per frame), so that targets sharing a detector (AprilTags of one
  /// family) detect each frame at most once. Targets with nothing shared ignore it.
  virtual void beginFrame(uint64_t frameSeq) { (void)frameSeq; }
};

}  // namespace edgetrack
