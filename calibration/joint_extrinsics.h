// SPDX-License-Identifier: Apache-2.0
// Several cameras' extrinsics at once from one board moved through their shared volume (Ceres).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "common/camera_model.h"
#include "common/pose.h"
#include "fusion/extrinsics.h"
#include "tracker/board.h"

namespace edgetrack {

class CheckerboardTracker;

/// The board seen by one camera in one frame (one placement of the board).
struct BoardSighting {
  int camera = 0;  ///< index into the cameras given to solveJointExtrinsics
  int frame = 0;   ///< 0..frameCount-1; sightings of one frame were taken at the same time
  /// Every inner corner, in the board's canonical order (BoardSpec::objectPoints), pixels.
  std::vector<Eigen::Vector2d> cornersPx;
  Pose cameraFromTarget;  ///< the tracker's pose: the initial value
};

/// Finds the board in `gray` with `tracker` (reset first: still images) and fills `out`'s corners
/// and pose; false when the board is not found, is ambiguous, or not every corner was seen.
bool sightBoard(CheckerboardTracker& tracker, const cv::Mat& gray, const CameraModel& camera,
                BoardSighting& out);

struct JointOptions {
  int referenceCamera = 0;  ///< its pose is fixed at the identity: the others are relative to it
  /// Huber loss: a corner residual beyond this many pixels counts linearly, not squared.
  double robustLossPx = 1.0;
  /// Outlier frames: a frame in which one camera's RMS corner residual exceeds outlierFactor
  /// times the median over every sighting, clamped to [minOutlierRmsPx, maxFrameRmsPx], is
  /// dropped and the problem solved again, up to maxOutlierRounds times. Per camera, not over
  /// the frame: the other cameras' good corners would dilute one camera's misdetection, and the
  /// frame's own board pose absorbs much of it, which is why the limit follows the median.
  double outlierFactor = 5.0;
  double minOutlierRmsPx = 0.1;
  double maxFrameRmsPx = 1.0;
  int maxOutlierRounds = 3;
};

struct JointResult {
  /// Per camera: its pose relative to the reference camera (referenceFromCamera, the extrinsics
  /// with the reference camera as the world) and that pose's 6x6 covariance in the convention of
  /// fusion/extrinsics.h (zero for the reference camera), scaled by the residuals' variance.
  std::vector<PoseWithCovariance> referenceFromCamera;
  /// The spanning tree of the initialisation: the camera each was chained from (-1: the
  /// reference) and the frames the two saw together.
  std::vector<int> parent;
  std::vector<int> sharedFrames;
  std::vector<double> cameraRmsPx;   ///< over the camera's sightings in the frames kept
  std::vector<int> cameraSightings;  ///< sightings in the frames kept
  std::vector<double> frameRmsPx;    ///< per frame; NaN for a frame seen by fewer than 2 cameras
  std::vector<double> frameWorstSightingRmsPx;  ///< per frame, its worst camera's RMS
  std::vector<bool> frameOutlier;         ///< dropped: frameWorstSightingRmsPx above the limit
  double outlierLimitPx = 0;              ///< the limit of the last round
  std::vector<Pose> referenceFromTarget;  ///< per frame (identity where unused)
  int framesUsed = 0;
  int outlierFrames = 0;
  double rmsPx = 0;  ///< over every corner kept
  int iterations = 0;
};

/// Solves one least-squares problem over every camera's pose and every frame's board pose, the
/// residuals being the board corners' reprojection errors (each corner undistorted once with its
/// camera's distortion, then compared in the pinhole image: pixels scaled by fx, fy) under a
/// Huber loss. Initial values: the relative camera poses averaged over the frames two cameras
/// share, chained from the reference along a maximum spanning tree of the co-visibility graph
/// (edge weight: frames shared), and each frame's board pose from one camera that saw it. Frames
/// seen by fewer than two cameras add nothing and are left out. Returns nullopt with *error when
/// a camera is never seen together with a chained one, or the solve fails.
std::optional<JointResult> solveJointExtrinsics(const std::vector<CameraModel>& cameras,
                                                const BoardSpec& board,
                                                const std::vector<BoardSighting>& sightings,
                                                int frameCount, const JointOptions& options,
                                                std::string* error);

}  // namespace edgetrack
