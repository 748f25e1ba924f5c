// SPDX-License-Identifier: Apache-2.0
// Finds one checkerboard in a gray image and estimates its pose by IPPE and LM refinement.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "tracker/board.h"
#include "tracker/checkerboard_detector.h"
#include "tracker/grid_refiner.h"
#include "tracker/pose_history.h"
#include "tracker/pose_solver.h"
#include "tracker/target_tracker.h"

namespace edgetrack {

/// Which detector a full search uses (CheckerboardOptions::detector).
enum class BoardDetector : uint8_t { kSaddle, kOpenCv };

/// "saddle" or "opencv", as configuration files spell them.
inline const char* boardDetectorName(BoardDetector d) {
  return d == BoardDetector::kOpenCv ? "opencv" : "saddle";
}

struct CheckerboardOptions {
  /// Above this RMS reprojection error (pixels) the pose is refused (kHighReprojection).
  double maxReprojectionErrorPx = 1.0;
  /// The two IPPE solutions are flagged kAmbiguous when best / second-best RMS error exceeds this
  /// ratio and they differ by more than ambiguityMinAngleDeg (two near-equal poses are harmless).
  double ambiguityRatio = 0.7;
  double ambiguityMinAngleDeg = 2.0;
  /// Smallest mean grey-level difference between the board's dark and light squares for which the
  /// 180-degree ordering is decided; below it the board is reported not found rather than guessed.
  double minColourContrast = 10.0;
  /// cornerSubPix half window = this fraction of the smallest corner spacing, clamped.
  double subPixWindowFraction = 0.4;
  int minSubPixHalfWindow = 2;   ///< pixels
  int maxSubPixHalfWindow = 11;  ///< pixels
  /// The full search's detector. kSaddle, the default: CheckerboardDetector, a few milliseconds
  /// on any 1080p frame, board or not, stopped at the search's deadline; squares down to ~4 px
  /// (the 5 mm board to ~1 m on a 1080p, 60-degree camera), noisy, foreshortened past 75
  /// degrees. kOpenCv: cv::findChessboardCorners, kept for comparison (see fastCheck); it cannot
  /// be stopped once started.
  BoardDetector detector = BoardDetector::kSaddle;
  /// kOpenCv only. CALIB_CB_FAST_CHECK: a frame without the board costs 5-15 ms instead of
  /// 130-190 ms (1080p), but boards whose squares are under ~12 px in the image are rejected (the
  /// 9x6, 5 mm board beyond ~0.37 m). Off, the search first looks where clusters of X-junctions
  /// are (locateBoards, ~40 ms a 1080p frame), each region warped to squares of ~12 px
  /// (findChessboardCornersSB, then findChessboardCorners), then the whole frame, then once more
  /// at twice the size: a frame without the board costs all three, unbounded under noise.
  bool fastCheck = true;
  /// Refine the corners by fitting the board's grid lines (GridRefiner); off: cornerSubPix only.
  bool gridRefinement = true;
  /// GridRefinerOptions::centredBelowPx: grid lines closer than this get centred edge profiles,
  /// wider ones the centroid. 12 keeps a tracked frame near 0.1 ms; a larger value (1e4: every
  /// board) lowers the error of near boards under blur and noise by 13-37 % for ~0.7 ms more a
  /// refinement on squares of ~15 px.
  double centredProfilesBelowPx = GridRefinerOptions{}.centredBelowPx;
  /// Once found, refine the board where the last poses predict it instead of searching the
  /// whole frame; the full search runs only when that fails. Allocation-free.
  bool trackingMode = true;
  /// Most milliseconds a frame waits for the full search; 0: wait for it however long it takes.
  /// With a budget the search runs on a worker thread: a frame it overruns gets no pose (flag
  /// kSearchPending) instead of stalling the pipeline, and its late result seeds the next frame
  /// like a tracking prediction. kSaddle stops a search one more budget after its frame's
  /// deadline; OpenCV's cannot be stopped (it has taken minutes on single noisy frames).
  double searchBudgetMs = 0;

  /// Empty if usable, else the first bad field.
  std::string validate() const;
};

/// Detects a BoardSpec board (CheckerboardDetector, or OpenCV's detector), refines corners, orders
/// them in the board frame of board.h (resolving OpenCV's 180-degree ordering flips by image
/// handedness and square colour) and solves the pose. Not thread-safe: it reuses its buffers across
/// frames.
class CheckerboardTracker : public TargetTracker {
 public:
  /// Returns nullptr and sets *error (if non-null) when `board` or `options` is invalid.
  static std::unique_ptr<CheckerboardTracker> create(uint16_t id, const BoardSpec& board,
                                                     const CheckerboardOptions& options,
                                                     std::string* error);

  ~CheckerboardTracker() override;

  /// True while an asynchronous full search is still running (tests, diagnostics).
  bool searchPending() const;

  uint16_t id() const override { return id_; }
  TargetKind kind() const override { return TargetKind::kCheckerboard; }
  void process(const cv::Mat& gray, const CameraModel& camera, TargetObservation& out) override;
  /// Forgets the last pose: the next frame gets a full search.
  void reset() override { history_.clear(); }

  const BoardSpec& board() const { return board_; }
  /// The corners of the last found board in canonical order (index j * innerCornersX + i), pixels.
  const std::vector<cv::Point2f>& corners() const { return canonical_; }

 private:
  struct Search;

  CheckerboardTracker(uint16_t id, const BoardSpec& board, const CheckerboardOptions& options);

  /// Full search. Fills out (except timing); returns false with out.flags saying why when not
  /// found.
  bool detect(const cv::Mat& gray, const CameraModel& camera, TargetObservation& out);
  /// The full search on the worker, waiting for it until `deadline` at most.
  bool searchBounded(const cv::Mat& gray, const CameraModel& camera,
                     std::chrono::steady_clock::time_point deadline, TargetObservation& out);
  /// The full search's corners (canonical_) to sub-pixel: the grid refiner, cornerSubPix.
  void refineFound(const cv::Mat& gray, const CameraModel& camera, TargetObservation& out);
  bool frameFits(const cv::Mat& gray, const CameraModel& camera, TargetObservation& out) const;
  /// Tracking mode: refines the corners predicted from the last poses; false when the board is
  /// not where it was predicted (the caller then searches). Does not allocate.
  bool track(const cv::Mat& gray, const CameraModel& camera, TargetObservation& out);
  /// From canonical_ to a checked pose in out; `warmStart` skips IPPE (tracking mode).
  bool solve(const CameraModel& camera, const Pose* warmStart, TargetObservation& out);
  double squareContrast(const cv::Mat& gray, const std::vector<cv::Point2f>& corners) const;
  int solveIppe(const cv::Matx33d& k, const cv::Matx<double, 5, 1>& dist, Pose out[4]);

  uint16_t id_;
  BoardSpec board_;
  CheckerboardOptions options_;
  std::vector<cv::Point3f> objectPoints_;
  // Reused across frames so that steady-state frames allocate little.
  std::vector<cv::Point2f> corners_;
  std::vector<cv::Point2f> canonical_;
  std::vector<cv::Point2f> projected_;
  std::vector<cv::Mat> rvecs_;
  std::vector<cv::Mat> tvecs_;
  std::vector<cv::Point3f> turnedObjectPoints_;  // objectPoints_ turned 90 degrees about z
  std::vector<Eigen::Vector3d> targetPoints_;    // objectPoints_ in double, for refinePose
  std::vector<Eigen::Vector2d> normalised_;
  GridRefiner refiner_;
  CheckerboardDetector detector_;
  // Tracking state: the last found poses, for the prediction of the next frame.
  PoseHistory history_;
  // The asynchronous full search (searchBudgetMs > 0 only).
  std::shared_ptr<Search> search_;
  std::thread thread_;
};

}  // namespace edgetrack
