// SPDX-License-Identifier: Apache-2.0
// Finds a checkerboard's inner corners in a gray frame: saddle points grown into the board's grid.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace edgetrack {

/// When a search must give up: a deadline, a flag another thread may raise, or both.
struct SearchStop {
  /// time_point::max(): no deadline.
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  /// Not owned; may be null. Raised (true) by another thread to stop the search.
  const std::atomic<bool>* flag = nullptr;

  bool reached() const {
    if (flag != nullptr && flag->load(std::memory_order_relaxed)) return true;
    return deadline != std::chrono::steady_clock::time_point::max() &&
           std::chrono::steady_clock::now() >= deadline;
  }
};

struct CheckerboardDetectorOptions {
  /// Smallest grey-level difference between a junction's light and dark squares (the quadrant
  /// test every grid corner passes). The squares' colours decide the board's origin later with
  /// CheckerboardOptions::minColourContrast; this one keeps faint clutter out of the grid.
  double minContrast = 10.0;
  /// Smallest saddle response (dxy^2 - dxx dyy of the blurred image, grey levels^2 / px^4) a
  /// junction must have. A sharp junction between squares C grey levels apart gives ~0.07 C^2
  /// (the rendered 5 mm board at 0.3 m: ~2500), so 25 admits junctions of ~20 grey levels.
  double minResponse = 25.0;
  /// Junctions kept per pass, strongest first: bounds the cost of the grid search on clutter.
  int maxJunctions = 4096;
  /// Junctions tried as the start of a grid per pass, strongest first.
  int maxSeeds = 256;
  /// Largest grid step searched from a seed, in pixels of the pass's image (the half-size pass
  /// runs first, so this is ~2x as many pixels of the frame there).
  double maxStepPx = 90.0;
};

/// What detect() found; kCancelled when the SearchStop was reached first.
enum class DetectStatus : uint8_t { kFound, kNotFound, kCancelled };

/// Finds every inner corner of one innerCornersX x innerCornersY checkerboard.
///
/// Two passes, a half-size image first (boards whose squares are over ~8 px, the common case,
/// at a quarter of the cost) and then the frame itself (squares down to ~4 px): each computes a
/// saddle-point response (the negative Hessian determinant of the image blurred by a 3 x 3
/// binomial: large where two edges cross, ~0 along an edge, negative on blobs; libcbdetect and
/// OpenCV's sector-based detector use the same idea at coarser cost) and keeps its local maxima.
/// From the strongest junctions it grows a grid: a seed's two steps are the shortest pair of
/// vectors to its neighbours whose four squares alternate light and dark; each step predicts
/// the next corner
/// from the last ones (quadratic along a line, so perspective and lens distortion are followed),
/// takes the junction nearest the prediction, and accepts it only if its four squares alternate
/// light and dark as a checkerboard's must, with the parity its grid position demands. The paper
/// around a board ends the growth: its outer corners are L-shaped, one square short. A grid of
/// exactly the board's size (either way round) is the answer.
///
/// Why our own and not cv::findChessboardCorners: that one thresholds the whole frame and links
/// every quad it finds. With its fast check it rejects boards whose squares are under ~12 px;
/// without it a frame without a board costs hundreds of milliseconds, and under sensor noise its
/// quad search has run for minutes on a single frame, with no way to stop it. This one costs a
/// bounded few milliseconds on any 1080p frame and checks `stop` inside every loop.
///
/// Buffers are sized on the first frame of a size and reused: detect() allocates nothing on
/// later frames of that size. Not thread-safe; one instance per thread.
class CheckerboardDetector {
 public:
  CheckerboardDetector(int innerCornersX, int innerCornersY,
                       const CheckerboardDetectorOptions& options = {});

  /// `gray` is a borrowed GRAY8 image (any stride), not copied. On kFound, `corners` holds the
  /// innerCornersX x innerCornersY corners row-major (innerCornersX per row) in the board's grid
  /// order up to its symmetries (the caller fixes the origin by handedness and colour), in pixels
  /// of `gray` with OpenCV's convention (pixel centres at integers), to ~0.3 px. Otherwise
  /// `corners` is left empty.
  DetectStatus detect(const cv::Mat& gray, std::vector<cv::Point2f>& corners,
                      const SearchStop& stop = {});

  /// Junctions the last pass kept (tests, diagnostics), in that pass's image's pixels.
  int lastJunctionCount() const { return static_cast<int>(junctions_.size()); }

 private:
  struct Junction {
    float x = 0, y = 0;  // sub-pixel position, pass image pixels
    float response = 0;
    float ux[2] = {0, 0}, uy[2] = {0, 0};  // unit directions of the two edges through it
    bool used = false;                     // part of a grid already tried
    bool symmetric = false;                // pointSymmetric(): tried as a seed first
  };

  // One pass over `image` (the frame or its half-size copy); `scale` maps its pixels to the
  // frame's: x_frame = scale * x + offset.
  DetectStatus detectAt(const cv::Mat& image, float scale, float offset,
                        std::vector<cv::Point2f>& corners, const SearchStop& stop);
  bool findJunctions(const cv::Mat& image, const SearchStop& stop);
  void indexJunctions(int cols, int rows);
  // Grows a grid from junction `seed`; true with the board's corners in grid_ order when it
  // has the board's size.
  bool growFrom(int seed, const SearchStop& stop);
  bool pointSymmetric(int x, int y, double hxx, double hyy, double hxy) const;
  int nearest(float px, float py, float radius, int from) const;
  // The four squares around (x, y) with grid steps s (along i) and t (along j): +1 when the
  // squares at +-(s + t) / 2 are the light ones, -1 when they are the dark ones, 0 when the four
  // are not two alike light and two alike dark by minContrast.
  int quadrantParity(float x, float y, float sx, float sy, float tx, float ty) const;
  // The board growFrom() found, row-major, innerCornersX per row, in the pass image's pixels.
  void extract(std::vector<cv::Point2f>& corners) const;

  int nx_;
  int ny_;
  CheckerboardDetectorOptions options_;
  cv::Mat half_;     // the frame at half size (2 x 2 means)
  cv::Mat blurred_;  // the pass's image under the 3 x 3 binomial
  std::vector<uint16_t> columnSums_;
  std::vector<int32_t> responseRows_;  // three rows of the response, a ring
  std::vector<int32_t> blockMax_;      // the maximum of each kScanBlock pixels of the row scanned
  std::vector<Junction> junctions_;
  std::vector<int> binStart_;  // junctions by cell of a coarse grid over the image
  std::vector<int> binOrder_;
  int binCols_ = 0, binRows_ = 0;
  std::vector<int> seeds_;
  // The grid being grown: cells (i, j), i, j in [-gridHalf_, gridHalf_], each a junction or -1.
  int gridHalf_;
  std::vector<int> grid_;
  std::vector<int> queue_;
  int imin_ = 0, imax_ = 0, jmin_ = 0, jmax_ = 0;
  // The board's first cell in the grid, and whether its rows run along j.
  int boardI_ = 0, boardJ_ = 0;
  bool boardTransposed_ = false;
};

}  // namespace edgetrack
