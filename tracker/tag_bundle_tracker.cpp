// SPDX-License-Identifier: Apache-2.0
// A tagged object (a rigid set of tags) as one target: one PnP over every visible tag's corners.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "tracker/apriltag_internal.h"
#include "tracker/apriltag_pose.h"
#include "tracker/distortion.h"

namespace edgetrack {
namespace {

constexpr int kMaxCorners = kMaxLayoutTags * 4;
// Tags seen more obliquely than this (angle between the face normal and the line of sight) are
// not tracked: their edges are too foreshortened to refine well.
constexpr double kMaxTrackAngleDeg = 72;
// Faces seen more obliquely than this are dropped from the solve when at least two others are
// seen better: their corners are a few times less accurate (measured: 0.2 px RMS at 75 degrees
// against 0.02-0.05 px face-on), and the solver has no weights.
constexpr double kMaxSolveAngleDeg = 70;
// While tracking, the shared full detection is started (without waiting) at least this often, to
// pick up faces that tracking alone did not find.
constexpr int kDiscoveryPeriodFrames = 15;
// ... and at most this often while a face that should be visible is not tracked.
constexpr int kMissedDiscoveryFrames = 3;
// A tag whose residual under the bundle pose is this many times the others' (and above a pixel
// floor) is an outlier: dropped and the bundle solved again.
constexpr double kOutlierFactor = 4.0;
constexpr double kOutlierFloorPx = 0.5;

class TagBundleTracker final : public TagTargetBase {
 public:
  TagBundleTracker(uint16_t id, std::shared_ptr<AprilTagDetector> detector, const TagLayout& layout)
      : TagTargetBase(id, TargetKind::kTagBundle, std::move(detector)), layout_(layout) {
    for (std::size_t t = 0; t < layout_.tags.size(); ++t) {
      const BundleTag& tag = layout_.tags[t];
      const Eigen::Isometry3d toObject = tag.tagToObject.isometry();
      for (int k = 0; k < 4; ++k) {
        local_[t][static_cast<std::size_t>(k)] = tagCorner(k, tag.sizeM);
        object_[t][static_cast<std::size_t>(k)] = toObject * local_[t][static_cast<std::size_t>(k)];
      }
      impl_.registerId(tag.tagId);
    }
  }

 private:
  int layoutIndex(int tagId) const {
    for (std::size_t t = 0; t < layout_.tags.size(); ++t) {
      if (layout_.tags[t].tagId == tagId) return static_cast<int>(t);
    }
    return -1;
  }
  bool isUsed(int t) const {
    for (int i = 0; i < usedCount_; ++i) {
      if (used_[static_cast<std::size_t>(i)] == t) return true;
    }
    return false;
  }
  void use(int t, const std::array<Eigen::Vector2d, 4>& corners) {
    if (isUsed(t) || usedCount_ >= kMaxLayoutTags) return;
    used_[static_cast<std::size_t>(usedCount_)] = t;
    corners_[static_cast<std::size_t>(usedCount_)] = corners;
    ++usedCount_;
  }
  /// Refines `seed` locally and checks the code of layout tag t; uses the tag if it passes.
  bool refineAndUse(const cv::Mat& gray, const CameraModel& camera, int t,
                    const std::array<Eigen::Vector2d, 4>& seed);
  bool track(const cv::Mat& gray, const CameraModel& camera, TargetObservation& out) override;
  bool acquire(const cv::Mat& gray, const CameraModel& camera,
               std::chrono::steady_clock::time_point deadline, TargetObservation& out) override;
  /// One pose from every used tag's corners, outlier tags dropped; fills out.
  bool solve(const CameraModel& camera, const Pose* warm, TargetObservation& out);
  /// One solve over the used tags except `exclude` (-1: none).
  bool solveOnce(const CameraModel& camera, const Pose* warm, const AprilTagOptions& options,
                 int exclude, TargetObservation& out);
  /// RMS residual (pixels) of each used tag under `pose`.
  void tagResiduals(const CameraModel& camera, const Pose& pose, double* rms) const;
  double tagArea(int i) const;
  void drop(int i);

  TagLayout layout_;
  std::array<std::array<Eigen::Vector3d, 4>, kMaxLayoutTags> local_{};   // tag frame
  std::array<std::array<Eigen::Vector3d, 4>, kMaxLayoutTags> object_{};  // object frame
  // This frame's tags: layout indices and their corners (pixels); all fixed-size.
  int usedCount_ = 0;
  std::array<int, kMaxLayoutTags> used_{};
  std::array<std::array<Eigen::Vector2d, 4>, kMaxLayoutTags> corners_{};
  std::array<Eigen::Vector3d, kMaxCorners> points_{};
  std::array<Eigen::Vector2d, kMaxCorners> pixels_{};
  std::array<Eigen::Vector2d, kMaxCorners> normalised_{};
  int framesSinceDiscovery_ = 0;
  uint64_t lastDiscoverySeq_ = 0;  // the frame of the last detection looked through
};

bool TagBundleTracker::refineAndUse(const cv::Mat& gray, const CameraModel& camera, int t,
                                    const std::array<Eigen::Vector2d, 4>& seed) {
  std::array<Eigen::Vector2d, 4> refined;
  if (!refineAndVerifyTag(gray, camera, *impl_.family,
                          layout_.tags[static_cast<std::size_t>(t)].tagId, seed, impl_.options,
                          refined)) {
    return false;
  }
  use(t, refined);
  return true;
}

bool TagBundleTracker::track(const cv::Mat& gray, const CameraModel& camera,
                             TargetObservation& out) {
  usedCount_ = 0;
  const Pose predicted = history_.predict();
  const Eigen::Isometry3d objectToCamera = predicted.isometry();
  const double minFacing = std::cos(kMaxTrackAngleDeg * std::numbers::pi / 180);
  bool missed = false;  // a face that should be visible was not tracked
  for (std::size_t t = 0; t < layout_.tags.size(); ++t) {
    const Eigen::Isometry3d tagToCamera = objectToCamera * layout_.tags[t].tagToObject.isometry();
    const Eigen::Vector3d centre = tagToCamera.translation();
    if (!(centre.z() > 0)) continue;
    // The printed face is seen from its -z side: its z axis points away from the camera.
    const double facing = tagToCamera.linear().col(2).dot(centre.normalized());
    if (!(facing > minFacing)) continue;
    std::array<Eigen::Vector2d, 4> seed;
    if (!projectPoints(camera, predicted, object_[t].data(), 4, seed.data())) continue;
    if (!refineAndUse(gray, camera, static_cast<int>(t), seed) && facing > 0.5) missed = true;
  }
  // Faces turning into view are found by the shared full detection, run on its worker while
  // tracking carries on: a frame never waits for it here. It is started when a face that should
  // be visible was not tracked, and every kDiscoveryPeriodFrames anyway (asked again each frame
  // until the worker is free and the CPU budget allows); its result is collected in whichever
  // later frame it is ready (polling costs a lock) and refined on that frame.
  ++framesSinceDiscovery_;
  const bool start = (missed && framesSinceDiscovery_ >= kMissedDiscoveryFrames) ||
                     framesSinceDiscovery_ >= kDiscoveryPeriodFrames;
  const DetectionResult r = impl_.request(gray, std::chrono::steady_clock::now(), false, start);
  if (r.queued) framesSinceDiscovery_ = 0;
  const TagDetectionSet* set = r.fresh != nullptr ? r.fresh : r.stale;
  if (set != nullptr && set->frameSeq != lastDiscoverySeq_) {
    lastDiscoverySeq_ = set->frameSeq;
    for (int i = 0; i < set->count; ++i) {
      const TagDetection& d = set->tags[static_cast<std::size_t>(i)];
      const int t = layoutIndex(d.id);
      // Fresh or from an older frame, the detection is refined here before it is used.
      if (t >= 0 && !isUsed(t)) refineAndUse(gray, camera, t, d.corners);
    }
  }
  if (usedCount_ == 0) return false;
  return solve(camera, &predicted, out);
}

bool TagBundleTracker::acquire(const cv::Mat& gray, const CameraModel& camera,
                               std::chrono::steady_clock::time_point deadline,
                               TargetObservation& out) {
  usedCount_ = 0;
  framesSinceDiscovery_ = 0;
  const DetectionResult r = impl_.request(gray, deadline, true);
  if (r.fresh != nullptr) lastDiscoverySeq_ = r.fresh->frameSeq;
  if (r.fresh != nullptr) {
    for (int i = 0; i < r.fresh->count; ++i) {
      const TagDetection& d = r.fresh->tags[static_cast<std::size_t>(i)];
      const int t = layoutIndex(d.id);
      // Polished like a tracked tag; where that fails libapriltag's corners stand.
      if (t >= 0 && !refineAndUse(gray, camera, t, d.corners)) use(t, d.corners);
    }
    return usedCount_ > 0 && solve(camera, nullptr, out);
  }
  out.flags |= obsflags::kSearchPending;
  if (r.stale == nullptr) return false;
  for (int i = 0; i < r.stale->count; ++i) {
    const TagDetection& d = r.stale->tags[static_cast<std::size_t>(i)];
    const int t = layoutIndex(d.id);
    if (t >= 0) refineAndUse(gray, camera, t, d.corners);
  }
  if (usedCount_ == 0 || !solve(camera, nullptr, out)) return false;
  out.flags &= ~obsflags::kSearchPending;
  return true;
}

bool TagBundleTracker::solveOnce(const CameraModel& camera, const Pose* warm,
                                 const AprilTagOptions& options, int exclude,
                                 TargetObservation& out) {
  int n = 0;
  for (int i = 0; i < usedCount_; ++i) {
    if (i == exclude) continue;
    const auto t = static_cast<std::size_t>(used_[static_cast<std::size_t>(i)]);
    for (int k = 0; k < 4; ++k) {
      points_[static_cast<std::size_t>(n)] = object_[t][static_cast<std::size_t>(k)];
      pixels_[static_cast<std::size_t>(n)] =
          corners_[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)];
      ++n;
    }
  }
  Pose candidates[kMaxPoseCandidates];
  int c = 0;
  if (warm != nullptr) {
    candidates[c++] = *warm;
    if (usedCount_ - (exclude >= 0 ? 1 : 0) == 1) {
      // One face: the planar ambiguity of that face.
      const BundleTag& tag = layout_.tags[static_cast<std::size_t>(used_[exclude == 0 ? 1 : 0])];
      candidates[c++] = mirroredPlanarPose(*warm, tag.tagToObject.positionM,
                                           tag.tagToObject.orientation * Eigen::Vector3d::UnitZ());
    }
  } else {
    // IPPE on the largest tags seen: each of their planar solutions is a start for the bundle.
    int order[2] = {-1, -1};
    double area[2] = {0, 0};
    for (int i = 0; i < usedCount_; ++i) {
      if (i == exclude) continue;
      const double a = tagArea(i);
      if (a > area[0]) {
        order[1] = order[0];
        area[1] = area[0];
        order[0] = i;
        area[0] = a;
      } else if (a > area[1]) {
        order[1] = i;
        area[1] = a;
      }
    }
    for (int o : order) {
      if (o < 0) continue;
      const auto t = static_cast<std::size_t>(used_[static_cast<std::size_t>(o)]);
      std::array<Eigen::Vector2d, 4> normalised;
      for (int k = 0; k < 4; ++k) {
        normalised[static_cast<std::size_t>(k)] = undistortFromPixel(
            camera, corners_[static_cast<std::size_t>(o)][static_cast<std::size_t>(k)]);
      }
      Pose tagPoses[kMaxIppeCandidates];
      const int m = ippeSquareCandidates(normalised, layout_.tags[t].sizeM, tagPoses);
      const Eigen::Isometry3d objectToTag = layout_.tags[t].tagToObject.isometry().inverse();
      for (int s = 0; s < m && c < kMaxPoseCandidates; ++s) {
        candidates[c++] = Pose::fromIsometry(tagPoses[s].isometry() * objectToTag);
      }
    }
  }
  const Pose* prior =
      warm != nullptr ? warm : (priorAge_ <= kMaxPriorAge ? &history_.last() : nullptr);
  return solveCandidates(camera, points_.data(), pixels_.data(), n, candidates, c, prior, options,
                         normalised_.data(), out);
}

double TagBundleTracker::tagArea(int i) const {
  const auto& q = corners_[static_cast<std::size_t>(i)];
  const Eigen::Vector2d d1 = q[2] - q[0];
  const Eigen::Vector2d d2 = q[3] - q[1];
  return 0.5 * std::abs(d1.x() * d2.y() - d1.y() * d2.x());
}

void TagBundleTracker::tagResiduals(const CameraModel& camera, const Pose& pose,
                                    double* rms) const {
  for (int i = 0; i < usedCount_; ++i) {
    const auto t = static_cast<std::size_t>(used_[static_cast<std::size_t>(i)]);
    std::array<Eigen::Vector2d, 4> px;
    if (!projectPoints(camera, pose, object_[t].data(), 4, px.data())) {
      rms[i] = 1e9;
      continue;
    }
    double s = 0;
    for (std::size_t k = 0; k < 4; ++k)
      s += (px[k] - corners_[static_cast<std::size_t>(i)][k]).squaredNorm();
    rms[i] = std::sqrt(s / 4);
  }
}

void TagBundleTracker::drop(int i) {
  for (int j = i; j + 1 < usedCount_; ++j) {
    used_[static_cast<std::size_t>(j)] = used_[static_cast<std::size_t>(j + 1)];
    corners_[static_cast<std::size_t>(j)] = corners_[static_cast<std::size_t>(j + 1)];
  }
  --usedCount_;
}

bool TagBundleTracker::solve(const CameraModel& camera, const Pose* warm, TargetObservation& out) {
  // Outliers first, with the error limit relaxed so that one bad tag cannot fail the whole
  // solve before it is found; then the final solve under the real limit.
  AprilTagOptions relaxed = impl_.options;
  relaxed.maxReprojectionErrorPx = 1e9;
  const uint32_t flagsIn = out.flags;
  Pose start;
  bool haveStart = false;
  while (usedCount_ >= 2) {
    TargetObservation trial = out;
    if (!solveOnce(camera, haveStart ? &start : warm, relaxed, -1, trial)) break;
    start = trial.pose;
    haveStart = true;
    double rms[kMaxLayoutTags];
    tagResiduals(camera, trial.pose, rms);
    double worst = 0;
    for (int i = 0; i < usedCount_; ++i) worst = std::max(worst, rms[i]);
    if (worst <= kOutlierFloorPx) break;  // every tag fits: nothing to reject
    // Least squares spreads one bad tag's error over all of them, so each tag is judged by
    // the pose of the others (leave one out): an outlier misses it by far more than they miss
    // themselves.
    int worstTag = -1;
    double worstScore = 0;
    for (int i = 0; i < usedCount_; ++i) {
      TargetObservation loo = out;
      if (!solveOnce(camera, &start, relaxed, i, loo)) continue;
      double r[kMaxLayoutTags];
      tagResiduals(camera, loo.pose, r);
      double others = 0;
      for (int j = 0; j < usedCount_; ++j) {
        if (j != i) others = std::max(others, r[j]);
      }
      if (!(r[i] > std::max(kOutlierFloorPx, kOutlierFactor * others))) continue;
      double score = r[i] / std::max(others, 0.05);
      // Two tags that disagree look alike either way round: trust the larger one.
      if (usedCount_ == 2) score = 1.0 / tagArea(i);
      if (score > worstScore) {
        worstScore = score;
        worstTag = i;
      }
    }
    if (worstTag < 0) break;
    drop(worstTag);
  }
  if (haveStart && usedCount_ >= 3) {
    const double minFacing = std::cos(kMaxSolveAngleDeg * std::numbers::pi / 180);
    std::array<double, kMaxLayoutTags> facing{};
    int good = 0;
    for (int i = 0; i < usedCount_; ++i) {
      const Eigen::Isometry3d tagToCamera =
          start.isometry() *
          layout_.tags[static_cast<std::size_t>(used_[static_cast<std::size_t>(i)])]
              .tagToObject.isometry();
      facing[static_cast<std::size_t>(i)] =
          tagToCamera.linear().col(2).dot(tagToCamera.translation().normalized());
      good += facing[static_cast<std::size_t>(i)] >= minFacing ? 1 : 0;
    }
    if (good >= 2) {
      for (int i = usedCount_ - 1; i >= 0; --i) {
        if (facing[static_cast<std::size_t>(i)] < minFacing) drop(i);
      }
    }
  }
  out.flags = flagsIn;
  if (!solveOnce(camera, haveStart ? &start : warm, impl_.options, -1, out)) return false;
  if (haveStart && warm == nullptr) {
    // The relaxed pass chose among the IPPE starts; measure the ambiguity from them too.
    TargetObservation again = out;
    again.flags = flagsIn;
    if (solveOnce(camera, nullptr, impl_.options, -1, again) &&
        rotationAngleBetween(again.pose.orientation, out.pose.orientation) < 1e-3) {
      out = again;
    }
  }
  out.tagCount = static_cast<uint16_t>(usedCount_);
  // Listed in layout order, so the same set of faces always reads the same.
  std::array<int, kMaxLayoutTags> sorted = used_;
  std::sort(sorted.begin(), sorted.begin() + usedCount_);
  for (int i = 0; i < usedCount_; ++i) {
    out.tagIds[static_cast<std::size_t>(i)] = static_cast<int16_t>(
        layout_.tags[static_cast<std::size_t>(sorted[static_cast<std::size_t>(i)])].tagId);
  }
  return true;
}

}  // namespace

std::unique_ptr<TargetTracker> makeTagBundleTracker(uint16_t targetId,
                                                    std::shared_ptr<AprilTagDetector> detector,
                                                    const TagLayout& layout, std::string* error) {
  const auto fail = [&](std::string message) -> std::unique_ptr<TargetTracker> {
    if (error != nullptr) *error = fmt::format("tag bundle target {}: {}", targetId, message);
    return nullptr;
  };
  if (!detector) return fail("no detector");
  if (std::string e = validateLayout(layout); !e.empty()) return fail("layout: " + e);
  if (layout.family != detector->options().family)
    return fail(fmt::format("layout family {} differs from the detector's {}",
                            tagFamilyName(layout.family),
                            tagFamilyName(detector->options().family)));
  return std::make_unique<TagBundleTracker>(targetId, std::move(detector), layout);
}

}  // namespace edgetrack
