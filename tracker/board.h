// SPDX-License-Identifier: Apache-2.0
// The checkerboard's geometry and the board frame every module agrees on.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/types.hpp>

namespace edgetrack {

/// A checkerboard counted in inner corners (where four squares meet), as OpenCV counts it.
///
/// Board frame (the renderer, the tracker and the `pose` CLI all follow it): squares (i, j) with
/// i = 0..innerCornersX along the longer side and j = 0..innerCornersY; square (i, j) covers
/// x in [(i-1) s, i s], y in [(j-1) s, j s] and is black when i + j is even, so square (0, 0) is a
/// black corner square. The origin is the inner corner shared by squares (0, 0) and (1, 1); z = x
/// cross y points into the board, away from a viewer of the printed face. A board facing the
/// camera with its x to the right and y down therefore has the identity orientation.
struct BoardSpec {
  int innerCornersX = 0;   ///< inner corners along the longer side (squares - 1)
  int innerCornersY = 0;   ///< inner corners along the shorter side
  double squareSizeM = 0;  ///< metres

  /// Parses "9x6:0.005" (inner corners x inner corners : square size in metres). The two counts
  /// may come in either order; the result has the longer side as X. Returns nullopt and sets
  /// *error (if non-null) when the text is malformed or the board fails validate().
  static std::optional<BoardSpec> parse(const std::string& text, std::string* error);

  /// Empty if usable, else why not. Refuses non-finite or non-positive square sizes, fewer than
  /// 3x2 inner corners, X shorter than Y, and boards that look the same rotated by 180 degrees
  /// (both square counts even or both odd), whose origin could not be told apart.
  std::string validate() const;

  /// Inner corner (i, j) at (i s, j s, 0), in the order i fastest: index j * innerCornersX + i,
  /// which is the order of CheckerboardTracker's canonical corners.
  std::vector<cv::Point3f> objectPoints() const;

  int cornerCount() const { return innerCornersX * innerCornersY; }
};

}  // namespace edgetrack
