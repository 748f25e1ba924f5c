// SPDX-License-Identifier: Apache-2.0
// The daemon's frame loop: source -> tracker -> publisher, with the status it reports.
#include "pipeline/pipeline.h"

#include <algorithm>
#include <cerrno>
#include <cmath>

#include "common/clock.h"

namespace edgetrack {
namespace {

// The last line of defence before the wire: whatever the tracker says, a pose that is not finite,
// not in front of the camera or not a rotation is never published as good.
bool publishable(const TargetObservation& obs, double maxReprojectionPx) {
  if (!obs.found) return false;
  const Eigen::Vector3d& p = obs.pose.positionM;
  const Eigen::Quaterniond& q = obs.pose.orientation;
  if (!p.allFinite() || !q.coeffs().allFinite()) return false;
  if (p.z() <= 0) return false;
  if (std::abs(q.norm() - 1.0) > 1e-6) return false;
  if (!std::isfinite(obs.reprojectionErrorPx) || obs.reprojectionErrorPx > maxReprojectionPx) {
    return false;
  }
  return true;
}

void copyPose(const Pose& pose, double position[3], double wxyz[4]) {
  for (int i = 0; i < 3; ++i) position[i] = pose.positionM[i];
  const Eigen::Quaterniond q = pose.orientation.normalized();
  // One hemisphere on the wire (w >= 0), so consumers that difference quaternions see no sign
  // flips.
  const double s = q.w() < 0 ? -1.0 : 1.0;
  wxyz[0] = s * q.w();
  wxyz[1] = s * q.x();
  wxyz[2] = s * q.y();
  wxyz[3] = s * q.z();
}

}  // namespace

Pipeline::Pipeline(FrameSource& source, Tracker& tracker, Publisher& publisher,
                   const PipelineOptions& options)
    : source_(source), tracker_(tracker), publisher_(publisher), options_(options) {
  pose_.camera_id = options_.cameraId;
  truth_.camera_id = options_.cameraId;
  status_.camera_id = options_.cameraId;
  intervalStartUtime_ = monotonicUtime();
  stateSinceUtime_ = intervalStartUtime_;
}

void Pipeline::setState(int8_t state) {
  if (state == state_) return;
  state_ = state;
  stateSinceUtime_ = monotonicUtime();
}

int Pipeline::step(int timeoutMs) {
  FrameView view;
  const int rc = source_.dequeue(view, timeoutMs);
  if (rc < 0) return rc;
  FrameLease lease(source_, view);

  if (haveSequence_ && view.sequence > lastSequence_ + 1) {
    framesDroppedBySequence_ += view.sequence - lastSequence_ - 1;
  }
  lastSequence_ = view.sequence;
  haveSequence_ = true;
  ++framesProcessed_;
  ++intervalFrames_;

  const int trackRc = tracker_.process(view, result_);
  if (trackRc == -EDOM) {
    setState(lcmt_status::STATE_CALIBRATION_MISMATCH);
  } else if (trackRc == -EINVAL) {
    ++framesRefused_;  // a corrupt view: no pose, counted with the source's refused frames
  } else if (state_ == lcmt_status::STATE_STARTING ||
             state_ == lcmt_status::STATE_CALIBRATION_MISMATCH) {
    setState(lcmt_status::STATE_RUNNING);
  }
  // Ground truth first: a monitor that sees a pose has already seen the truth of its frame.
  if (view.truth != nullptr) publishTruth(view);
  if (trackRc == 0) publishObservations(view);
  // After the poses are out: whatever the observer does costs them no latency.
  if (trackRc == 0 && observer_ != nullptr) observer_->onFrame(view, result_);
  return 0;
}

void Pipeline::publishTruth(const FrameView& frame) {
  truth_.sequence = static_cast<int64_t>(frame.sequence);
  truth_.exposure_utime = frame.exposureUtime + options_.clockOffsetUs;
  for (uint32_t i = 0; i < frame.truth->count; ++i) {
    const TruthPose& t = frame.truth->targets[i];
    truth_.target_id = t.targetId;
    copyPose(t.pose, truth_.position_m, truth_.orientation_wxyz);
    publisher_.publishTruth(truth_);
    if (options_.worldFromCamera) {
      const Pose& c = *options_.worldFromCamera;
      Pose world;
      world.orientation = c.orientation * t.pose.orientation;
      world.positionM = c.orientation * t.pose.positionM + c.positionM;
      copyPose(world, truth_.position_m, truth_.orientation_wxyz);
      publisher_.publishWorldTruth(truth_);
    }
  }
}

void Pipeline::publishObservations(const FrameView& frame) {
  targetCount_ = result_.count;
  for (uint32_t i = 0; i < result_.count; ++i) {
    const TargetObservation& obs = result_.targets[i];
    targetIds_[i] = obs.targetId;
    if (!publishable(obs, options_.maxReprojectionPx)) continue;
    ++intervalFound_[i];
    pose_.sequence = static_cast<int64_t>(frame.sequence);
    pose_.exposure_utime = frame.exposureUtime + options_.clockOffsetUs;
    pose_.available_utime = frame.availableUtime + options_.clockOffsetUs;
    pose_.target_id = obs.targetId;
    pose_.target_kind = static_cast<int8_t>(obs.kind);
    copyPose(obs.pose, pose_.position_m, pose_.orientation_wxyz);
    pose_.covariance_valid = obs.covarianceValid;
    for (int k = 0; k < 36; ++k)
      pose_.covariance[k] = obs.covarianceValid ? obs.covariance[k] : 0.0;
    pose_.reprojection_error_px = obs.reprojectionErrorPx;
    pose_.corner_count = obs.cornerCount;
    pose_.flags = static_cast<int32_t>(obs.flags | obsflags::kFound);
    pose_.processing_us = obs.processingUs;
    pose_.ambiguity = obs.ambiguity;
    pose_.tag_count = obs.tagCount;
    for (int k = 0; k < lcmt_pose::MAX_TAGS; ++k)
      pose_.tag_ids[k] = k < obs.tagCount ? obs.tagIds[static_cast<std::size_t>(k)] : 0;
    const int64_t publishUtime = monotonicUtime();
    pose_.publish_utime = publishUtime + options_.clockOffsetUs;
    pose_.publish_wall_utime = wallUtime();
    if (publisher_.publishPose(pose_) == 0) {
      ++posesPublished_;
      ++intervalPoses_;
      latency_.record(publishUtime - frame.availableUtime);
    }
  }
}

void Pipeline::publishStatusIfDue(int64_t nowUtime, bool force) {
  const int64_t interval = nowUtime - intervalStartUtime_;
  if (!force && interval < options_.statusPeriodUs) return;
  const SourceCounters c = source_.counters();
  status_.utime = nowUtime + options_.clockOffsetUs;
  status_.wall_utime = wallUtime();
  status_.state = state_;
  status_.interval_us = interval;
  status_.frames_received = static_cast<int64_t>(c.delivered);
  // A source that counts its own drops sees the same gaps the sequence numbers show; the larger
  // of the two covers sources that do not count.
  status_.frames_dropped = static_cast<int64_t>(std::max(c.dropped, framesDroppedBySequence_));
  status_.frames_errored = static_cast<int64_t>(c.errored + framesRefused_);
  status_.poses_published = static_cast<int64_t>(posesPublished_);
  const double seconds = interval > 0 ? interval * 1e-6 : 1.0;
  status_.frame_rate_hz = intervalFrames_ / seconds;
  status_.pose_rate_hz = intervalPoses_ / seconds;
  status_.latency_count = static_cast<int32_t>(latency_.count());
  const bool haveLatency = latency_.count() > 0;
  status_.latency_p50_us = haveLatency ? latency_.percentile(50.0) : 0;
  status_.latency_p99_us = haveLatency ? latency_.percentile(99.0) : 0;
  status_.latency_max_us = haveLatency ? latency_.max() : 0;
  status_.num_targets = static_cast<int32_t>(targetCount_);
  for (uint32_t i = 0; i < kMaxTargets; ++i) {
    const bool used = i < targetCount_;
    status_.target_id[i] = used ? targetIds_[i] : 0;
    status_.target_found_rate[i] = used && intervalFrames_ > 0
                                       ? static_cast<double>(intervalFound_[i]) / intervalFrames_
                                       : 0.0;
    intervalFound_[i] = 0;
  }
  status_.time_in_state_us = std::max<int64_t>(nowUtime - stateSinceUtime_, 0);
  if (c.supervised) {
    status_.camera_losses = static_cast<int64_t>(c.cameraLosses);
    status_.camera_reopens = static_cast<int64_t>(c.cameraReopens);
    status_.camera_open_failures = c.openFailures;
    status_.camera_last_errno = c.lastErrno;
    status_.camera_retry_in_us = c.presence == CameraPresence::kStreaming
                                     ? 0
                                     : std::max<int64_t>(c.nextAttemptUtime - nowUtime, 0);
  }
  if (tagDetectors_ != nullptr) {
    int64_t cpuUs = 0;
    int64_t run = 0;
    int64_t skipped = 0;
    for (const auto& d : *tagDetectors_) {
      const AprilTagCounters t = d->counters();
      cpuUs += t.detectionCpuUs;
      run += static_cast<int64_t>(t.fullDetections);
      skipped += static_cast<int64_t>(t.skippedForBudget);
    }
    status_.detection_cpu_share =
        interval > 0 ? static_cast<double>(cpuUs - detectionCpuUsAtIntervalStart_) /
                           static_cast<double>(interval)
                     : 0.0;
    status_.detections_run = run;
    status_.detections_skipped = skipped;
    detectionCpuUsAtIntervalStart_ = cpuUs;
  }
  publisher_.publishStatus(status_);
  latency_.reset();
  intervalFrames_ = 0;
  intervalPoses_ = 0;
  intervalStartUtime_ = nowUtime;
}

int8_t reportedState(const SourceCounters& source, int8_t pipelineState) {
  switch (source.presence) {
    case CameraPresence::kWaitingForCamera:
      return lcmt_status::STATE_WAITING_FOR_CAMERA;
    case CameraPresence::kCameraLost:
      return lcmt_status::STATE_CAMERA_LOST;
    case CameraPresence::kStreaming:
      break;
  }
  if (pipelineState == lcmt_status::STATE_WAITING_FOR_CAMERA ||
      pipelineState == lcmt_status::STATE_CAMERA_LOST) {
    return lcmt_status::STATE_STARTING;
  }
  return pipelineState;
}

}  // namespace edgetrack
