// SPDX-License-Identifier: Apache-2.0
// The daemon's frame loop: source -> tracker -> publisher, with the status it reports.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "capture/frame_source.h"
#include "tracker/apriltag.h"
#include "tracker/observation.h"
#include "tracker/tracker.h"
#include "transport/latency_stats.h"
#include "transport/publisher.h"

#include "edgetrack/lcmt_pose.hpp"
#include "edgetrack/lcmt_status.hpp"
#include "edgetrack/lcmt_truth.hpp"

namespace edgetrack {

struct PipelineOptions {
  uint16_t cameraId = 0;
  int64_t statusPeriodUs = 1000000;
  double maxReprojectionPx = 1.0;  ///< poses above this RMS are withheld, not published
  /// Added to every CLOCK_MONOTONIC stamp published (poses, status, truth), microseconds: a
  /// simulated host whose clock is offset from the master's. Latency is measured without it.
  int64_t clockOffsetUs = 0;
  /// Set (synthetic cameras placed in a world): each frame's truth is published a second time,
  /// composed as worldFromCamera * cameraFromTarget, with Publisher::publishWorldTruth.
  std::optional<Pose> worldFromCamera;
};

/// Sees each tracked frame with its result, inside Pipeline::step on the frame loop, before the
/// frame goes back to its source (the view is valid only during the call). It must neither block
/// nor allocate: it is on the frame path.
class FrameObserver {
 public:
  virtual ~FrameObserver() = default;
  virtual void onFrame(const FrameView& frame, const TrackResult& result) = 0;
};

/// One camera's pipeline. Everything it needs per frame (messages, the track result, latency
/// histogram) is allocated in the constructor; step() itself does not allocate, apart from what the
/// tracker's full search does (see docs/DESIGN.md).
///
/// Single-threaded by design: the frame loop calls step() and publishStatusIfDue() in turn. The
/// source, tracker and publisher are borrowed and must outlive the pipeline.
class Pipeline {
 public:
  Pipeline(FrameSource& source, Tracker& tracker, Publisher& publisher,
           const PipelineOptions& options);

  /// Takes the next frame (waiting at most timeoutMs), tracks it, publishes ground truth (if the
  /// source has it) and every pose found, and hands the frame back to the source.
  /// Returns 0, -EAGAIN when no frame came, or the source's error (-EPIPE: the stream ended).
  int step(int timeoutMs);

  /// Publishes the status message when a period has passed since the last one (or `force`).
  void publishStatusIfDue(int64_t nowUtime, bool force = false);

  /// The AprilTag detectors inside the tracker, whose detection cost and budget refusals the
  /// status reports (borrowed; must outlive the pipeline). nullptr: none.
  void setTagDetectors(const std::vector<std::shared_ptr<AprilTagDetector>>* detectors) {
    tagDetectors_ = detectors;
  }

  /// Shown every frame the tracker accepted (borrowed; must outlive the pipeline, or be reset to
  /// nullptr first). nullptr: none.
  void setFrameObserver(FrameObserver* observer) { observer_ = observer; }

  /// The state reported on the status channel (lcmt_status::STATE_*).
  void setState(int8_t state);
  int8_t state() const { return state_; }

  uint64_t posesPublished() const { return posesPublished_; }
  uint64_t framesProcessed() const { return framesProcessed_; }
  const TrackResult& lastResult() const { return result_; }

 private:
  void publishTruth(const FrameView& frame);
  void publishObservations(const FrameView& frame);

  FrameSource& source_;
  Tracker& tracker_;
  Publisher& publisher_;
  PipelineOptions options_;

  TrackResult result_;
  lcmt_pose pose_{};
  lcmt_truth truth_{};
  lcmt_status status_{};
  LatencyStats latency_;

  int8_t state_ = lcmt_status::STATE_STARTING;
  int64_t stateSinceUtime_ = 0;  ///< when state_ last changed (time_in_state_us)
  const std::vector<std::shared_ptr<AprilTagDetector>>* tagDetectors_ = nullptr;
  FrameObserver* observer_ = nullptr;
  int64_t detectionCpuUsAtIntervalStart_ = 0;
  uint64_t framesProcessed_ = 0;
  uint64_t posesPublished_ = 0;
  uint64_t framesDroppedBySequence_ = 0;
  uint64_t framesRefused_ = 0;  // views the tracker refused as corrupt
  uint64_t lastSequence_ = 0;
  bool haveSequence_ = false;
  // Counts over the current status interval.
  int64_t intervalStartUtime_ = 0;
  uint64_t intervalFrames_ = 0;
  uint64_t intervalPoses_ = 0;
  uint32_t intervalFound_[kMaxTargets] = {};
  uint16_t targetIds_[kMaxTargets] = {};
  uint32_t targetCount_ = 0;
};

/// The lcmt_status state to publish, given the pipeline's own and the source's counters: while a
/// supervised camera is away, WAITING_FOR_CAMERA or CAMERA_LOST; once it streams again, STARTING
/// in place of those (the pipeline turns it into RUNNING on the next tracked frame); otherwise
/// the pipeline's.
int8_t reportedState(const SourceCounters& source, int8_t pipelineState);

}  // namespace edgetrack
