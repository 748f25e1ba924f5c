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

class AprilTagTracker final : public TagTargetBase {
 public:
  AprilTagTracker(uint16_t id, std::shared_ptr<AprilTagDetector> detector, int tagId, double sizeM)
      : TagTargetBase(id, TargetKind::kAprilTag, std::move(detector)),
        tagId_(tagId),
        sizeM_(sizeM) {
    for (int k = 0; k < 4; ++k) points_[static_cast<std::size_t>(k)] = tagCorner(k, sizeM);
    impl_.registerId(tagId);
  }

 private:
  bool track(const cv::Mat& gray, const CameraModel& camera, TargetObservation& out) override;
  bool acquire(const cv::Mat& gray, const CameraModel& camera,
               std::chrono::steady_clock::time_point deadline, TargetObservation& out) override;
  bool finish(const CameraModel& camera, const std::array<Eigen::Vector2d, 4>& corners,
              const Pose* warm, const TagCornerCovariance* covariance, TargetObservation& out);

  int tagId_;
  double sizeM_;
  std::array<Eigen::Vector3d, 4> points_{};
};

bool AprilTagTracker::track(const cv::Mat& gray, const CameraModel& camera,
                            TargetObservation& out) {
  const Pose predicted = history_.predict();
  std::array<Eigen::Vector2d, 4> corners;
  if (!projectTagCorners(camera, predicted, points_, corners)) return false;
  std::array<Eigen::Vector2d, 4> refined;
  TagCornerCovariance covariance;
  if (!refineAndVerifyTag(gray, camera, *impl_.family, tagId_, corners, impl_.options, refined,
                          &covariance)) {
    return false;
  }
  return finish(camera, refined, &predicted, &covariance, out);
}

bool AprilTagTracker::acquire(const cv::Mat& gray, const CameraModel& camera,
                              std::chrono::steady_clock::time_point deadline,
                              TargetObservation& out) {
  const DetectionResult r = impl_.request(gray, deadline, true);
  std::array<Eigen::Vector2d, 4> refined;
  TagCornerCovariance covariance;
  if (r.fresh != nullptr) {
    const TagDetection* d = r.fresh->find(tagId_);
    if (d == nullptr) return false;
    // libapriltag's corners are good to ~0.3 px at decimate 2; its edges refined here are good
    // to a few hundredths. Where that fails the detector's own corners stand.
    const bool polished = refineAndVerifyTag(gray, camera, *impl_.family, tagId_, d->corners,
                                             impl_.options, refined, &covariance);
    return finish(camera, polished ? refined : d->corners, nullptr,
                  polished ? &covariance : nullptr, out);
  }
  out.flags |= obsflags::kSearchPending;
  // A late detection from a frame or two ago: refine it here like a prediction.
  const TagDetection* d = r.stale != nullptr ? r.stale->find(tagId_) : nullptr;
  if (d == nullptr) return false;
  if (!refineAndVerifyTag(gray, camera, *impl_.family, tagId_, d->corners, impl_.options, refined,
                          &covariance)) {
    return false;
  }
  if (!finish(camera, refined, nullptr, &covariance, out)) return false;
  out.flags &= ~obsflags::kSearchPending;  // found after all, from the late result
  return true;
}

bool AprilTagTracker::finish(const CameraModel& camera,
                             const std::array<Eigen::Vector2d, 4>& corners, const Pose* warm,
                             const TagCornerCovariance* covariance, TargetObservation& out) {
  const Pose* prior = priorAge_ <= kMaxPriorAge ? &history_.last() : nullptr;
  if (warm != nullptr) prior = warm;
  if (!solveSquarePose(camera, corners, points_, sizeM_, impl_.options, warm, prior, out))
    return false;
  // Four corners cannot tell their own error (solveCandidates leaves the covariance unknown); the
  // four edges' fits can, when the corners came from them.
  if (covariance != nullptr && covariance->valid) {
    out.covarianceValid =
        squarePoseCovariance(camera, out.pose, points_, covariance->c, out.covariance);
  }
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
