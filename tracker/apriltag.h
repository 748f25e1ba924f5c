// SPDX-License-Identifier: Apache-2.0
// AprilTag targets: one shared libapriltag detector per family, single tags and tagged objects.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <opencv2/core/mat.hpp>

#include "common/tag_layout.h"
#include "tracker/target_tracker.h"

namespace edgetrack {

/// The detector's knobs ([apriltag] in the daemon's config) and our filters on its output.
struct AprilTagOptions {
  TagFamily family = TagFamily::kTag36h11;
  // libapriltag's apriltag_detector_t fields.
  double decimate = 2.0;      ///< quad_decimate (>= 1)
  double blurSigma = 0.0;     ///< quad_sigma
  int threads = 1;            ///< nthreads
  bool refineEdges = true;    ///< refine_edges
  double sharpening = 0.25;   ///< decode_sharpening
  int minWhiteBlackDiff = 5;  ///< qtp.min_white_black_diff (raise it on noisy frames)
  // Filters applied to every detection.
  double minDecisionMargin = 30.0;  ///< below it a detection is dropped
  int maxHamming = 1;               ///< bits corrected; more is dropped (0..2)
  double borderMarginPx = 3.0;  ///< a corner this close to the image border: tag dropped, counted
  // Pose.
  double maxReprojectionErrorPx = 1.0;
  /// The two IPPE solutions are flagged kAmbiguous when best / second-best RMS error exceeds
  /// this ratio and they differ by more than ambiguityMinAngleDeg.
  double ambiguityRatio = 0.7;
  double ambiguityMinAngleDeg = 2.0;
  /// Refine predicted corners locally instead of detecting on the whole frame (allocation-free).
  bool trackingMode = true;
  /// Most milliseconds a frame waits for full detection (worker thread); 0: wait however long.
  /// Unused with `background`.
  double detectBudgetMs = 0;
  /// Full detection never holds up a frame: it runs on a copy of the frame beside the frame
  /// path, and its result, from an earlier frame, is refined on a later one like a tracking
  /// prediction (never published unrefined). The daemon's mode; off, a frame that acquires
  /// waits for its own detection (still images, sweeps).
  bool background = false;
  /// Most of one core full detection may use (thread CPU time, token bucket: CpuBudget in
  /// tracker/background_search.h); a detection wanted while the share is spent is skipped and
  /// counted. 0: no limit. In (0, 1].
  double maxCpuShare = 0;

  /// Empty if usable, else the first bad field.
  std::string validate() const;
};

/// What the detector has dropped and seen, totals since create() (for logs and status).
struct AprilTagCounters {
  uint64_t detections = 0;        ///< accepted detections of configured ids
  uint64_t rejectedBorder = 0;    ///< a corner within borderMarginPx of the image border
  uint64_t rejectedMargin = 0;    ///< decision margin below minDecisionMargin
  uint64_t rejectedHamming = 0;   ///< more than maxHamming bits corrected
  uint64_t unconfigured = 0;      ///< detections of ids no target is configured for
  uint64_t fullDetections = 0;    ///< full detections run to the end
  uint64_t skippedForBudget = 0;  ///< frames whose wanted full detection the CPU budget refused
  int64_t detectionCpuUs = 0;     ///< CPU time of all full detections (thread CPU clock)
};

/// One libapriltag detector (RAII over apriltag_detector_t and the family) shared by every tag
/// target and tagged object of its family, so that a frame is detected at most once whatever
/// the number of targets. Corners are reported in OpenCV's pixel convention (centre of the
/// first pixel at (0, 0); libapriltag's is (0.5, 0.5)).
class AprilTagDetector {
 public:
  static std::shared_ptr<AprilTagDetector> create(const AprilTagOptions& options,
                                                  std::string* error);
  virtual ~AprilTagDetector();

  const AprilTagOptions& options() const;
  AprilTagCounters counters() const;
  /// Ids seen in a frame with no target configured for them and not reported before: each id
  /// is returned once (the daemon logs it), then never again. Returns how many were written.
  int takeNewUnconfiguredIds(int* ids, int capacity);

  // The rest of the class (detection once per frame, result storage) is the implementation's.
  struct Impl;
  Impl& impl();

 protected:
  AprilTagDetector();
  std::unique_ptr<Impl> impl_;
};

/// A single tag of `tagId`, edge `sizeM`, reported as target `targetId` (kind kAprilTag).
/// Returns nullptr and sets *error if the id is not in the detector's family or the size is bad.
std::unique_ptr<TargetTracker> makeAprilTagTracker(uint16_t targetId,
                                                   std::shared_ptr<AprilTagDetector> detector,
                                                   int tagId, double sizeM, std::string* error);

/// A tagged object (kind kTagBundle): one pose from every visible tag of `layout`, outlier tags
/// rejected. The layout's family must be the detector's.
std::unique_ptr<TargetTracker> makeTagBundleTracker(uint16_t targetId,
                                                    std::shared_ptr<AprilTagDetector> detector,
                                                    const TagLayout& layout, std::string* error);

}  // namespace edgetrack
