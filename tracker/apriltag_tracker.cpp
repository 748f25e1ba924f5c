// SPDX-License-Identifier: Apache-2.0
// One AprilTag as a target: IPPE on its corners, LM, a tracking mode that refines its edges.
#include <chrono>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "tracker/apriltag_internal.h"
#include "tracker/apriltag_pose.h"
#include "tracker/distortion.h"

namespace edgetrack {
namespace {

class AprilTagTracker final : public TargetTracker {
 public:
  AprilTagTracker(uint16_t id, std::shared_ptr<AprilTagDetector> detector, int tagId, double sizeM)
      : id_(id),
        detector_(std::move(detector)),
        impl_(detector_->impl()),
        tagId_(tagId),
        sizeM_(sizeM) {
    for (int k = 0; k < 4; ++k) points_[static_cast<std::size_t>(k)] = tagCorner(k, sizeM);
    impl_.registerId(tagId);
  }

  uint16_t id() const override { return id_; }
  TargetKind kind() const override { return TargetKind::kAprilTag; }
  void beginFrame(uint64_t frameSeq) override {
    impl_.beginFrame(frameSeq);
    frameBegun_ = true;
  }
  void reset() override {
    tracking_ = false;
    havePrevious_ = false;
    priorAge_ = kNoPrior;
  }
  void process(const cv::Mat& gray, const CameraModel& camera, TargetObservation& out) override;

 private:
  static constexpr int kNoPrior = 1 << 20;
  // Frames a lost tag's last pose still decides between the IPPE solutions.
  static constexpr int kMaxPriorAge = 15;

  bool track(const cv::Mat& gray, const CameraModel& camera, TargetObservation& out);
  bool acquire(const cv::Mat& gray, const CameraModel& camera,
               std::chrono::steady_clock::time_point deadline, TargetObservation& out);
  bool finish(const CameraModel& camera, const std::array<Eigen::Vector2d, 4>& corners,
              const Pose* warm, TargetObservation& out);

  uint16_t id_;
  std::shared_ptr<AprilTagDetector> detector_;
  AprilTagDetector::Impl& impl_;
  int tagId_;
  double sizeM_;
  std::array<Eigen::Vector3d, 4> points_{};
  bool frameBegun_ = false;
  bool tracking_ = false;
  bool havePrevious_ = false;
  Pose lastPose_;
  Pose previousPose_;
  int priorAge_ = kNoPrior;  // frames since lastPose_ was found
};

void AprilTagTracker::process(const cv::Mat& gray, const CameraModel& camera,
                              TargetObservation& out) {
  const auto start = std::chrono::steady_clock::now();
  if (!frameBegun_) impl_.beginStandaloneFrame();
  frameBegun_ = false;
  out = TargetObservation{};
  out.targetId = id_;
  out.kind = TargetKind::kAprilTag;
  bool found = false;
  if (gray.empty() || gray.type() != CV_8UC1) {
    // not found
  } else if (gray.cols != camera.width || gray.rows != camera.height) {
    out.flags |= obsflags::kCalibrationMismatch;
  } else {
    try {
      if (tracking_ && impl_.options.trackingMode) {
        found = track(gray, camera, out);
        if (found) {
          out.flags |= obsflags::kTracked;
        } else {
          out = TargetObservation{};  // a failed track leaves no trace
          out.targetId = id_;
          out.kind = TargetKind::kAprilTag;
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
    havePrevious_ = tracking_;
    previousPose_ = lastPose_;
    lastPose_ = out.pose;
    tracking_ = true;
    priorAge_ = 0;
  } else {
    tracking_ = false;
    havePrevious_ = false;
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

bool AprilTagTracker::track(const cv::Mat& gray, const CameraModel& camera,
                            TargetObservation& out) {
  const Pose predicted = predictPose(lastPose_, havePrevious_ ? &previousPose_ : nullptr);
  std::array<Eigen::Vector2d, 4> corners;
  if (!projectTagCorners(camera, predicted, points_, corners)) return false;
  std::array<Eigen::Vector2d, 4> refined;
  if (!refineAndVerifyTag(gray, camera, *impl_.family, tagId_, corners, impl_.options, refined))
    return false;
  return finish(camera, refined, &predicted, out);
}

bool AprilTagTracker::acquire(const cv::Mat& gray, const CameraModel& camera,
                              std::chrono::steady_clock::time_point deadline,
                              TargetObservation& out) {
  const DetectionResult r = impl_.request(gray, deadline, true);
  std::array<Eigen::Vector2d, 4> refined;
  if (r.fresh != nullptr) {
    const TagDetection* d = r.fresh->find(tagId_);
    if (d == nullptr) return false;
    // libapriltag's corners are good to ~0.3 px at decimate 2; its edges refined here are good
    // to a few hundredths. Where that fails the detector's own corners stand.
    const bool polished =
        refineAndVerifyTag(gray, camera, *impl_.family, tagId_, d->corners, impl_.options, refined);
    return finish(camera, polished ? refined : d->corners, nullptr, out);
  }
  out.flags |= obsflags::kSearchPending;
  // A late detection from a frame or two ago: refine it here like a prediction.
  const TagDetection* d = r.stale != nullptr ? r.stale->find(tagId_) : nullptr;
  if (d == nullptr) return false;
  if (!refineAndVerifyTag(gray, camera, *impl_.family, tagId_, d->corners, impl_.options, refined))
    return false;
  if (!finish(camera, refined, nullptr, out)) return false;
  out.flags &= ~obsflags::kSearchPending;  // found after all, from the late result
  return true;
}

bool AprilTagTracker::finish(const CameraModel& camera,
                             const std::array<Eigen::Vector2d, 4>& corners, const Pose* warm,
                             TargetObservation& out) {
  const Pose* prior = priorAge_ <= kMaxPriorAge ? &lastPose_ : nullptr;
  if (warm != nullptr) prior = warm;
  if (!solveSquarePose(camera, corners, points_, sizeM_, impl_.options, warm, prior, out))
    return false;
  out.tagCount = 1;
  out.tagIds[0] = static_cast<int16_t>(tagId_);
  return true;
}

}  // namespace

std::unique_ptr<TargetTracker> makeAprilTagTracker(uint16_t targetId,
                                                   std::shared_ptr<AprilTagDetector> detector,
                                                   int tagId, double sizeM, std::string* error) {
  const auto fail = [&](std::string message) -> std::unique_ptr<TargetTracker> {
    if (error != nullptr) *error = fmt::format("apriltag target {}: {}", targetId, message);
    return nullptr;
  };
  if (!detector) return fail("no detector");
  const TagFamily family = detector->options().family;
  if (tagId < 0 || tagId >= tagFamilyIdCount(family))
    return fail(fmt::format("id {} is not a {} id (0..{})", tagId, tagFamilyName(family),
                            tagFamilyIdCount(family) - 1));
  if (!(sizeM > 0) || !std::isfinite(sizeM))
    return fail(fmt::format("size must be > 0 m, got {}", sizeM));
  return std::make_unique<AprilTagTracker>(targetId, std::move(detector), tagId, sizeM);
}

}  // namespace edgetrack
