// SPDX-License-Identifier: Apache-2.0
// What the tracker reports for each configured target in one frame: fixed-size, never allocates.
#pragma once

#include <array>
#include <cstdint>

#include "capture/frame.h"
#include "common/pose.h"
#include "common/tag_layout.h"

namespace edgetrack {

enum class TargetKind : uint8_t {
  kCheckerboard = 1,
  kAprilTag = 2,
  kTagBundle = 3,
};

/// Bits of TargetObservation::flags (also carried on the wire in lcmt_pose.flags).
namespace obsflags {
inline constexpr uint32_t kFound = 1u << 0;      ///< the pose is valid
inline constexpr uint32_t kRefined = 1u << 1;    ///< iterative refinement converged
inline constexpr uint32_t kTracked = 1u << 2;    ///< came from tracking mode, not full search
inline constexpr uint32_t kAmbiguous = 1u << 3;  ///< planar ambiguity not clearly resolved
inline constexpr uint32_t kHighReprojection = 1u << 4;  ///< rejected: reprojection error too high
inline constexpr uint32_t kCalibrationMismatch = 1u << 5;  ///< frame size differs from calibration
inline constexpr uint32_t kGridRefined = 1u << 6;    ///< corners refined from whole grid lines
inline constexpr uint32_t kSearchPending = 1u << 7;  ///< the full search overran its budget
}  // namespace obsflags

struct TargetObservation {
  uint16_t targetId = 0;
  TargetKind kind = TargetKind::kCheckerboard;
  bool found = false;
  Pose pose;                       ///< target frame -> camera frame; valid only if found
  double reprojectionErrorPx = 0;  ///< RMS over the corners used, pixels
  uint16_t cornerCount = 0;        ///< corners used for the pose
  uint32_t flags = 0;              ///< obsflags bits
  bool covarianceValid = false;    ///< false: covariance is unknown, not zero
  /// Row-major 6x6 covariance of (x, y, z [m], rx, ry, rz [rad], rotation vector perturbation in
  /// the camera frame), valid only if covarianceValid.
  std::array<double, 36> covariance{};
  double processingUs = 0;  ///< time this target took in this frame, microseconds
  /// Planar targets: RMS reprojection error of the chosen pose over that of the other planar
  /// (IPPE) solution, 0..1; near 1 the two are indistinguishable. 0: no alternative was solved.
  double ambiguity = 0;
  /// AprilTag ids whose corners went into the pose (one for a tag; the visible, inlying tags of
  /// a tagged object); 0 for boards.
  uint16_t tagCount = 0;
  std::array<int16_t, kMaxLayoutTags> tagIds{};
};

struct TrackResult {
  uint32_t count = 0;
  std::array<TargetObservation, kMaxTargets> targets{};
};

}  // namespace edgetrack
