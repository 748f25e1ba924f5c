// SPDX-License-Identifier: Apache-2.0
// Sub-pixel position of one straight edge across a short profile.
#include "tracker/edge_profile.h"

#include <array>
#include <cstddef>

namespace edgetrack {

// Why re-centre: with the window off centre by a quarter pixel the two ends are biased
// unequally, and a defocus of 0.7 px moved a tag's edge by up to 0.08 px. After one re-centring
// the worst case is 0.006 px, after two 0.005 px (a 1-D model of sigma 0.7).
double fineEdge(const cv::Mat& g, const Eigen::Vector2d& q, const Eigen::Vector2d& n, double peak,
                double halfWidth, double polarity, int passes, EdgeLevels& levels) {
  constexpr double kFine = 0.25;
  const int fine = static_cast<int>(std::round(2 * halfWidth / kFine));
  if (fine < 4 || fine >= kMaxEdgeProfile) return std::nan("");
  // The profile spans exactly +-window: a span of 2 x 2.2 px read in quarter pixels would end
  // 0.1 px beyond one side, and the area formula below would put the edge 0.1 px off.
  const double window = 0.5 * fine * kFine;
  std::array<double, kMaxEdgeProfile> f{};
  double centre = peak;
  double edge = peak;
  for (int pass = 0; pass < passes; ++pass) {
    for (int j = 0; j <= fine; ++j) {
      const Eigen::Vector2d p = q + (centre - window + j * kFine) * n;
      f[static_cast<std::size_t>(j)] = bilinear(g, p.x(), p.y());
    }
    if (!levels.fixed) {
      levels.lo = 0.5 * (f[0] + f[1]);
      levels.hi = 0.5 * (f[static_cast<std::size_t>(fine)] + f[static_cast<std::size_t>(fine - 1)]);
    }
    const double lo = levels.lo;
    const double hi = levels.hi;
    if (!(polarity * (hi - lo) >= kMinEdgeContrast)) return std::nan("");
    double area = 0;  // trapezoid integral of the profile normalised to 0 (lo) .. 1 (hi)
    for (int j = 0; j < fine; ++j) {
      const double fa = (f[static_cast<std::size_t>(j)] - lo) / (hi - lo);
      const double fb = (f[static_cast<std::size_t>(j + 1)] - lo) / (hi - lo);
      area += 0.5 * (fa + fb) * kFine;
    }
    edge = centre + window - area;
    // The edge sits within a pixel of `peak`; anything else is not one edge (and re-centring
    // further would read beyond the band the caller checked is in the image).
    if (!(std::abs(edge - peak) <= 1.0)) return std::nan("");
    centre = edge;
  }
  return edge;
}

}  // namespace edgetrack
