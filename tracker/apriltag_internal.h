// SPDX-License-Identifier: Apache-2.0
// Internals shared by the AprilTag detector, the single-tag tracker and the tag-bundle tracker.
#pragma once

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "common/camera_model.h"
#include "common/pose.h"
#include "tracker/apriltag.h"
#include "tracker/apriltag_family.h"
#include "tracker/background_search.h"
#include "tracker/pose_history.h"
#include "tracker/target_tracker.h"

struct apriltag_detector;

namespace edgetrack {

/// Most detections kept from one frame; more are dropped (and counted as detections only).
inline constexpr int kMaxTagDetections = 128;

/// One accepted libapriltag detection in our conventions.
struct TagDetection {
  int id = 0;
  int hamming = 0;
  float decisionMargin = 0;
  /// Pixels, OpenCV's convention; corner k is tagCorner(k) of the tag frame (see below).
  std::array<Eigen::Vector2d, 4> corners{};
};

/// The tag-frame corner k (metres) of a tag of edge `sizeM`: libapriltag's corner order, which
/// is also the point order cv::SOLVEPNP_IPPE_SQUARE requires:
/// 0 (-s/2, +s/2), 1 (+s/2, +s/2), 2 (+s/2, -s/2), 3 (-s/2, -s/2).
Eigen::Vector3d tagCorner(int k, double sizeM);

/// The result of one full detection.
struct TagDetectionSet {
  uint64_t frameSeq = 0;  ///< the frame it was detected in
  int count = 0;
  std::array<TagDetection, kMaxTagDetections> tags{};
  /// The detection of `id`, or nullptr.
  const TagDetection* find(int id) const;
};

/// What a tracker gets when it asks for this frame's full detection.
struct DetectionResult {
  /// This frame's detections, or nullptr while they are still being computed (pending).
  const TagDetectionSet* fresh = nullptr;
  /// The latest older frame's detections, at most 30 frames old, or nullptr: to be refined
  /// on this frame like a tracking prediction, never used as they are.
  const TagDetectionSet* stale = nullptr;
  bool pending = false;  ///< no detection of this frame is ready (running, refused or none)
  bool queued = false;   ///< a detection of this frame has been started (by any caller)
};

/// What a full detection dropped, for the counters.
struct TagRejections {
  int border = 0;
  int margin = 0;
  int hamming = 0;
};

/// libapriltag on `gray`, filtered by `options`, into `out` (what it drops goes to `rejected`).
/// Allocates (libapriltag does, every call); its arrays are freed before it returns.
void detectTags(apriltag_detector* td, const AprilTagOptions& options, const cv::Mat& gray,
                TagDetectionSet& out, TagRejections& rejected);

/// Destroys libapriltag's detector.
struct AprilTagDetectorDeleter {
  void operator()(apriltag_detector* td) const;
};

/// The full detection as a BackgroundSearch job: libapriltag and the filters, run by the worker
/// on its copy of a frame; the frame loop reads the result once collected.
struct TagDetectionJob {
  AprilTagOptions options;
  // Held here too: a job still running when the detector is destroyed keeps its family (which
  // `td` points into) alive. Declared first, so it outlives `td`.
  std::shared_ptr<const TagFamilyHandle> family;
  std::unique_ptr<apriltag_detector, AprilTagDetectorDeleter> td;
  TagDetectionSet result;
  TagRejections rejected;

  void run(const cv::Mat& image);
};

struct AprilTagDetector::Impl {
  AprilTagOptions options;
  std::shared_ptr<const TagFamilyHandle> family;

  // Which ids some target wants (registered at target creation) and which unconfigured ids
  // have been reported already. Sized once to the family's id count.
  std::vector<uint8_t> registered;
  std::vector<uint8_t> reported;
  std::vector<int> newUnconfigured;  // capacity = id count: push_back never reallocates
  mutable std::mutex mutex;          // counters and unconfigured ids (read from other threads)
  AprilTagCounters counters;

  // Per-frame state, frame-loop thread only.
  uint64_t frameSeq = 1;
  bool queuedThisFrame = false;
  bool skippedThisFrame = false;
  bool haveDeadline = false;
  std::chrono::steady_clock::time_point frameDeadline{};
  bool haveCurrent = false;
  TagDetectionSet current;  // the latest detections handed to the trackers
  CpuBudget budget;
  /// The budget's clock (monotonic microseconds); tests replace it.
  int64_t (*nowUs)() = nullptr;
  std::unique_ptr<BackgroundSearch<TagDetectionJob>> search;

  Impl();
  ~Impl();
  /// Sets up libapriltag and the worker thread. Empty on success, else why not.
  std::string init(const AprilTagOptions& o);
  /// A target wants `id`: its detections are not "unconfigured".
  void registerId(int id);
  /// A new frame: `seq` from the Tracker's per-frame hook; the same seq twice is one frame.
  /// Collects a detection the worker has finished since, so every target of the frame sees it.
  void beginFrame(uint64_t seq);
  /// A new frame for a target driven without a Tracker (no per-frame hook).
  void beginStandaloneFrame() { beginFrame(frameSeq + 1); }
  /// This frame's full detection, run at most once per frame whatever the number of callers,
  /// on the worker thread, on a copy of `gray`. `deadline` bounds the wait when detectBudgetMs
  /// > 0 (the earliest deadline of the frame's callers wins); `wait` false, or options.background:
  /// start it and return at once (the result is collected in a later frame). `start` false:
  /// only collect what the worker has finished, start nothing (polling). A start the CPU
  /// budget refuses is skipped and counted (once per frame). Allocation-free after the first
  /// frame.
  DetectionResult request(const cv::Mat& gray, std::chrono::steady_clock::time_point deadline,
                          bool wait, bool start = true);

 private:
  void collect();
};

/// What a single tag and a tagged object share as targets: the shared detector and its per-frame
/// hook, process()'s skeleton (check the frame, track where the last poses predict, else full
/// detection within the budget, never an exception out) and the memory of the last two poses.
/// A subclass says how it tracks and how it acquires.
class TagTargetBase : public TargetTracker {
 public:
  uint16_t id() const final { return id_; }
  TargetKind kind() const final { return kind_; }
  void beginFrame(uint64_t frameSeq) final;
  void reset() final;
  void process(const cv::Mat& gray, const CameraModel& camera, TargetObservation& out) final;

 protected:
  TagTargetBase(uint16_t id, TargetKind kind, std::shared_ptr<AprilTagDetector> detector);

  static constexpr int kNoPrior = 1 << 20;
  /// Frames a lost target's last pose still decides between planar solutions.
  static constexpr int kMaxPriorAge = 15;

  /// Refine where the last poses predict the target; false leaves `out` to be cleared.
  virtual bool track(const cv::Mat& gray, const CameraModel& camera, TargetObservation& out) = 0;
  /// Full detection, waiting until `deadline` at most.
  virtual bool acquire(const cv::Mat& gray, const CameraModel& camera,
                       std::chrono::steady_clock::time_point deadline, TargetObservation& out) = 0;

  std::shared_ptr<AprilTagDetector> detector_;
  AprilTagDetector::Impl& impl_;
  /// The poses of the last consecutive frames the target was found in; last() stays after a
  /// loss, as the prior of a late detection.
  PoseHistory history_;
  int priorAge_ = kNoPrior;  ///< frames since history_.last() was found

 private:
  void clear(TargetObservation& out) const;

  uint16_t id_;
  TargetKind kind_;
  bool frameBegun_ = false;
};

/// The covariance of a tag's four refined corners (px^2, rows x0 y0 x1 y1 ...), from the scatter
/// of the edge samples about the four fitted lines; valid only when they came from those lines.
struct TagCornerCovariance {
  bool valid = false;
  Eigen::Matrix<double, 8, 8> c = Eigen::Matrix<double, 8, 8>::Zero();
};

/// Tracking-mode refinement of one tag: the four outer edges of the square searched along their
/// normals around `predicted` (pixels, tagCorner order), fitted as lines and intersected.
/// `searchPx` bounds the search either side of each predicted edge. Allocation-free. Returns
/// false when an edge is not found clearly (occluded, out of the image, blurred away).
/// With a `camera` that has lens distortion the edges are fitted in its undistorted image, where
/// they are straight (a 50 mm tag at 0.25 m in the frame's corner bends by ~0.5 px).
bool refineTagCorners(const cv::Mat& gray, const TagFamilyHandle& family,
                      const std::array<Eigen::Vector2d, 4>& predicted, double searchPx,
                      std::array<Eigen::Vector2d, 4>& refined, const CameraModel* camera = nullptr,
                      TagCornerCovariance* covariance = nullptr);

/// The corners of a tag whose code has been read, refined by every edge of its cell grid (the
/// boundaries between cells of different colour, inner ones too, a few samples per cell side)
/// through one homography fitted to all of them: several times the edge length of the four
/// outer edges alone, so less noise. `corners` (tagCorner order) must already be within a few
/// tenths of a pixel; they are replaced only when the fit succeeds and stays within 0.5 px.
/// Allocation-free.
/// The grid is fitted in the camera's undistorted image (a homography there, not in pixels).
bool refineTagGrid(const cv::Mat& gray, const TagFamilyHandle& family, int id,
                   const CameraModel& camera, std::array<Eigen::Vector2d, 4>& corners);

/// Samples the cells of `id` (data bits and the border rings) through the homography of
/// `corners` and counts the cells that disagree with the family's code. Returns -1 when the
/// contrast is too low to read. Allocation-free.
int tagCodeMismatches(const cv::Mat& gray, const TagFamilyHandle& family, int id,
                      const std::array<Eigen::Vector2d, 4>& corners, double minContrast);

/// refineTagCorners() from `seed` with a search of 0.8 cell, then the code of `id` checked
/// (at most maxHamming cells wrong) and the border margin kept: how tracking mode measures a
/// tag, and how libapriltag's own corners (~0.3 px off at decimate 2) are polished. With
/// `covariance`, the corners' covariance when they came from the four edges (not on small tags,
/// whose corners come from the cell grid).
bool refineAndVerifyTag(const cv::Mat& gray, const CameraModel& camera,
                        const TagFamilyHandle& family, int id,
                        const std::array<Eigen::Vector2d, 4>& seed, const AprilTagOptions& options,
                        std::array<Eigen::Vector2d, 4>& refined,
                        TagCornerCovariance* covariance = nullptr);

/// One corner of `predicted` is within `marginPx` of the border (or outside the image).
bool nearImageBorder(const std::array<Eigen::Vector2d, 4>& corners, int width, int height,
                     double marginPx);

/// A start for the other planar solution of a plane seen at `pose`: the plane's normal (in the
/// target frame, through `centreTarget`) reflected about the line of sight to its centre, so
/// that LM finds the second minimum without OpenCV (allocation-free). Near face-on the
/// reflection is the pose itself, so the normal is tilted a little further instead.
Pose mirroredPlanarPose(const Pose& pose, const Eigen::Vector3d& centreTarget,
                        const Eigen::Vector3d& normalTarget);

/// IPPE_SQUARE (OpenCV) on the four undistorted corners, both solutions, solved four ways: as
/// given, with the corners turned by 90 degrees, and both again for the tag frame turned half
/// over about its x axis. OpenCV 4.6's rotation vectors are singular at 180 degrees, and a tag
/// facing the camera is a rotation of 180 degrees whatever its roll (its z axis points away):
/// turning it half over makes that rotation its roll, so one of the four solves is always far
/// from the singularity. Writes up to kMaxIppeCandidates tag->camera poses; returns how many.
/// Allocates (OpenCV).
inline constexpr int kMaxIppeCandidates = 8;
int ippeSquareCandidates(const std::array<Eigen::Vector2d, 4>& normalised, double sizeM,
                         Pose out[4]);

}  // namespace edgetrack
