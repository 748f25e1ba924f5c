// SPDX-License-Identifier: Apache-2.0
// Sub-pixel checkerboard corners from whole grid lines rather than one corner window at a time.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "common/camera_model.h"

namespace edgetrack {

struct GridRefinerOptions {
  /// Half-width in pixels of the band searched across an edge; shrunk on small squares so that the
  /// band never reaches the next edge.
  double bandHalfWidthPx = 3.0;
  /// Part of each segment between two grid points that is sampled: [margin, 1 - margin]. Keeps
  /// away from the corners, where two edges meet and neither profile is clean.
  double segmentMargin = 0.2;
  /// Smallest grey-level step across an edge for a sample to count.
  double minContrast = 12.0;
  /// A refined corner further than this from its starting point means something went wrong.
  double maxCornerShiftPx = 1.5;
  /// Passes of sample -> fit; the second re-centres the bands on the first pass's lines.
  int passes = 2;
  /// Where grid lines are under centredBelowPx apart (gridLineSpacing), each narrow pass's edge
  /// sample from a profile along the crossing grid lines (the normal on a face-on board),
  /// exactly as wide across the edge as +-0.4 of that spacing (at most bandHalfWidthPx) and
  /// re-centred on the edge (fineEdge). Elsewhere, or with false: the centroid of differences
  /// over a band of whole pixels around the predicted line, 0.3 of the smallest spacing (until
  /// 2026-12: biased by up to 0.05 px under blur); kept as the baseline that
  /// bench/tracker_bench measures against.
  bool centredProfiles = true;
  /// 12 px: wider spacings (boards nearer than ~0.4 m on the default camera) get the centroid,
  /// 20 times cheaper on squares of ~15 px (bench/tracker_bench: ~0.09 against ~1.7 ms a
  /// refinement), which keeps a tracked frame within its 0.2 ms budget. Its errors under the test
  /// bed's realistic profile are 3.4-4.5 times the Cramer-Rao bound there, against 2.4-3.9 with
  /// profiles (docs/ACCURACY.md); infinity gives every spacing profiles.
  double centredBelowPx = 12.0;
};

/// The smallest distance between two neighbouring parallel grid lines of `corners` (row-major,
/// x fastest): per cell of the inner-corner grid, the parallelogram's area over its longer side.
/// For a board seen without shear that is the smallest square's side; a board seen steeply and
/// from the side is sheared, and its squares are then much thinner than their sides (at 70
/// degrees of pitch near the frame's edge, 5.5 px across sides of 14 and 16). Windows and bands
/// around a corner or an edge must stay within this, or they reach the next line.
double gridLineSpacing(const std::vector<cv::Point2f>& corners, int innerCornersX,
                       int innerCornersY);

/// What one refinement measured, for tests and the test bed.
struct GridRefinerReport {
  int linesFitted = 0;
  int samples = 0;
  double worstLineRmsPx = 0;  ///< RMS distance of edge samples from their fitted line
  double maxShiftPx = 0;      ///< largest move of a corner from its starting point
};

/// Refines checkerboard corners by fitting every grid line of the board to its edge, and
/// intersecting the lines.
///
/// Why: a corner detector sees one small window per corner, so pixel quantisation and the window's
/// own bias leave errors of ~0.05 px on each corner, which at 0.3 m is several tenths of a degree
/// of tilt for a 45 mm board. A grid line, by contrast, is measured along its whole length (every
/// edge between two squares on it), and under a pinhole camera it stays exactly straight, so a
/// line fitted to hundreds of edge samples is an order of magnitude more precise, and so are the
/// intersections.
///
/// Each edge sample is the centroid of the intensity differences across the edge along one pixel
/// column (or row, for steep lines), or on small squares a centred profile (fineEdge): for an
/// edge blurred by any symmetric kernel, including the pixel's own box, either is the edge's
/// position. Near a corner the profiles keep clear of the crossing line's edge: on a sheared
/// board (seen steeply and from the side) the lines cross at angles down to ~25 degrees, so the
/// profiles there run along the crossing lines and the segments' ends are left out as far as
/// that needs.
///
/// With lens distortion the samples are undistorted before fitting and the intersections
/// distorted back, so the returned corners are in the image like the input ones.
///
/// Memory is reserved in the constructor for the board size; refine() does not allocate.
class GridRefiner {
 public:
  GridRefiner(int innerCornersX, int innerCornersY, const GridRefinerOptions& options = {});

  /// `corners` are the board's inner corners in canonical order (row-major, x fastest), pixels.
  /// On success they are replaced by the refined ones and true is returned; on failure (too few
  /// edge samples on a line, a line that does not fit, a corner that would move too far) they
  /// are left untouched and false is returned.
  /// `searchHalfWidthPx` widens the first pass's band for corners that are only predicted
  /// (tracking mode): it is clamped to 0.45 of the gridLineSpacing(), and the corners may then move
  /// that far.
  bool refine(const cv::Mat& gray, const CameraModel& camera, std::vector<cv::Point2f>& corners,
              GridRefinerReport* report = nullptr, double searchHalfWidthPx = 0);

 private:
  struct Line {
    // n . p = c with |n| = 1.
    double nx = 0, ny = 0, c = 0;
  };

  // Samples the edge between two image points into samples_, every `stride`-th pixel column
  // (or row); returns how many it added.
  int sampleSegment(const cv::Mat& gray, cv::Point2d a, cv::Point2d b, double bandHalf,
                    double margin, int stride);
  // The same, but each sample is fineEdge()'s: a profile along the unit direction `across`
  // (the crossing grid lines'), exactly +-bandHalf long and re-centred on the edge, every pixel
  // along the segment (the narrow passes, which measure the corners).
  int sampleSegmentFine(const cv::Mat& gray, cv::Point2d a, cv::Point2d b, cv::Point2d across,
                        double bandHalf, double margin);
  bool fitLine(std::size_t first, std::size_t last, Line& line, double& rms) const;

  int nx_;
  int ny_;
  GridRefinerOptions options_;
  std::vector<cv::Point2d> samples_;  // edge samples of the line being fitted
  std::vector<Line> rows_;            // lines y = j s, j = 0..ny-1
  std::vector<Line> cols_;            // lines x = i s, i = 0..nx-1
  std::vector<cv::Point2d> grid_;     // grid points (i, j), i = -1..nx, j = -1..ny
  std::vector<cv::Point2f> refined_;
  std::vector<cv::Point2f> start_;
};

}  // namespace edgetrack
