// SPDX-License-Identifier: Apache-2.0
// Where in a frame a checkerboard may be: clusters of X-junctions, found in bounded time.
#pragma once

#include <vector>

#include <opencv2/core/matx.hpp>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace edgetrack {

/// A part of the frame that holds a cluster of chessboard X-junctions (the inner corners).
struct BoardRegion {
  cv::Rect roi;          ///< the cluster's bounds plus two spacings each way, clipped
  double spacingPx = 0;  ///< median distance from a junction to its nearest neighbour
  int junctions = 0;     ///< junctions in the cluster
  /// The grid's two steps in the image (pixels): two short vectors of the junctions' lattice
  /// (medians over the cluster of each junction's nearest neighbour, and its nearest one at
  /// least 30 degrees off that direction), replaced by the pair of small combinations of them
  /// along which the image shows an edge all the way (on a sheared board a square's diagonal is
  /// the shortest vector), each then refined to a fraction of a pixel from the vectors that
  /// match it. step1 points right or down; det([step1 step2]) > 0. A foreshortened board has
  /// one short and one long step.
  cv::Vec2d step1;
  cv::Vec2d step2;
};

/// Finds the X-junctions of a GRAY8 frame with the ChESS response (Bennett and Lasenby, 2014:
/// 16 pixels on a circle of radius 3; opposite pixels alike, pixels a quarter turn apart unlike),
/// links junctions closer than a few of their own nearest-neighbour distances, and returns the
/// clusters of at least `minJunctions`, largest first, at most `maxRegions`.
///
/// Why: OpenCV's findChessboardCorners thresholds the whole frame and links every quad it finds;
/// with sensor noise on a flat background or clutter that is tens of thousands of quads and
/// seconds to minutes a frame. The response is one pass over the frame (tens of
/// milliseconds) and does not care about noise far from the board; a detector then only sees
/// the region.
std::vector<BoardRegion> locateBoards(const cv::Mat& gray, int minJunctions, int maxRegions);

}  // namespace edgetrack
