// SPDX-License-Identifier: Apache-2.0
// What a single tag and a tagged object share as targets: process()'s skeleton and pose memory.
#include <chrono>
#include <exception>

#include "tracker/apriltag_internal.h"

namespace edgetrack {

TagTargetBase::TagTargetBase(uint16_t id, TargetKind kind,
                             std::shared_ptr<AprilTagDetector> detector)
    : detector_(std::move(detector)), impl_(detector_->impl()), id_(id), kind_(kind) {}

void TagTargetBase::beginFrame(uint64_t frameSeq) {
  impl_.beginFrame(frameSeq);
  frameBegun_ = true;
}

void TagTargetBase::reset() {
  history_.clear();
  priorAge_ = kNoPrior;
}

void TagTargetBase::clear(TargetObservation& out) const {
  out = TargetObservation{};
  out.targetId = id_;
  out.kind = kind_;
}

void TagTargetBase::process(const cv::Mat& gray, const CameraModel& camera,
                            TargetObservation& out) {
  const auto start = std::chrono::steady_clock::now();
  if (!frameBegun_) impl_.beginStandaloneFrame();
  frameBegun_ = false;
  clear(out);
  bool found = false;
  if (gray.empty() || gray.type() != CV_8UC1) {
    // not found
  } else if (gray.cols != camera.width || gray.rows != camera.height) {
    out.flags |= obsflags::kCalibrationMismatch;
  } else {
    try {
      if (!history_.empty() && impl_.options.trackingMode) {
        found = track(gray, camera, out);
        if (found) {
          out.flags |= obsflags::kTracked;
        } else {
          clear(out);  // a failed track leaves no trace
        }
      }
      if (!found) {
        const auto deadline =
            start +
            std::chrono::microseconds(static_cast<int64_t>(impl_.options.detectBudgetMs * 1000));
        found = acquire(gray, camera, deadline, out);
      }
    } catch (const std::exception&) {
      found = false;  // cv::Exception or bad_alloc on a pathological frame: not found
    }
  }
  out.found = found;
  if (found) {
    history_.add(out.pose);
    priorAge_ = 0;
  } else {
    history_.clear();
    if (priorAge_ < kNoPrior) ++priorAge_;
    out.flags &= ~obsflags::kFound;
    out.pose = Pose{};
    out.covarianceValid = false;
    out.ambiguity = 0;
    out.tagCount = 0;
  }
  out.processingUs =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace edgetrack
