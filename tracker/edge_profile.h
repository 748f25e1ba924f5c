// SPDX-License-Identifier: Apache-2.0
// Sub-pixel position of one straight edge across a short profile: shared by the tag and the
// board refiners.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

namespace edgetrack {

/// Bilinear grey level at (x, y) of a GRAY8 image, OpenCV's pixel convention (pixel centres at
/// integers); the caller keeps (x, y) inside [0, cols - 2] x [0, rows - 2].
inline double bilinear(const cv::Mat& g, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x));
  const int y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0;
  const double fy = y - y0;
  const uint8_t* r0 = g.ptr<uint8_t>(y0) + x0;
  const uint8_t* r1 = g.ptr<uint8_t>(y0 + 1) + x0;
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

/// true when bilinear() may read at p, `margin` pixels to spare.
inline bool insideForBilinear(const cv::Mat& g, const Eigen::Vector2d& p, double margin) {
  return p.x() >= margin && p.y() >= margin && p.x() <= g.cols - 2 - margin &&
         p.y() <= g.rows - 2 - margin;
}

/// The grey levels either side of an edge: measured per sample, or given (`fixed`).
struct EdgeLevels {
  double lo = 0;  ///< the side the normal points away from
  double hi = 0;
  bool fixed = false;
};

/// Largest profile fineEdge() reads, in quarter pixels: half-widths up to ~15 px.
inline constexpr int kMaxEdgeProfile = 128;
/// Grey levels between the two sides of an edge below which a sample is not trusted.
inline constexpr double kMinEdgeContrast = 12.0;

/// Position along the unit normal `n` (from q) of the edge near `peak`, located by the area
/// under the profile normalised between the two levels, which is exact for a box-filtered step
/// (each pixel the mean over its footprint) and for any symmetric blur of one. `polarity` is +1
/// when the image gets brighter along n, -1 when darker. NaN if the profile holds no such edge
/// within a pixel of `peak`, or is too weak (kMinEdgeContrast).
///
/// The profile spans exactly +-halfWidth (rounded to quarter pixels) and is re-centred on its
/// own estimate `passes - 1` times: the levels are read at the window's ends, where a blurred edge
/// has not quite levelled off, and only a window centred on the edge biases both ends alike.
/// The caller keeps q + (peak +- (halfWidth + passes)) n inside the image (insideForBilinear).
/// With `levels.fixed` the levels are not read but given.
double fineEdge(const cv::Mat& g, const Eigen::Vector2d& q, const Eigen::Vector2d& n, double peak,
                double halfWidth, double polarity, int passes, EdgeLevels& levels);

}  // namespace edgetrack
