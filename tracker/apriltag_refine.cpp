// SPDX-License-Identifier: Apache-2.0
// Tracking mode for tags: edges refined around a prediction, code bits checked, pose helpers.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

#include "tracker/apriltag_internal.h"
#include "tracker/apriltag_pose.h"

namespace edgetrack {
namespace {

constexpr int kMaxEdgeSamples = 64;
constexpr int kMaxProfile = 128;
// Grey levels between the two sides of an edge below which a sample is not trusted.
constexpr double kMinEdgeContrast = 12.0;

// Bilinear grey level at (x, y), OpenCV's pixel convention; the caller keeps (x, y) inside.
inline double bilinear(const cv::Mat& g, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x));
  const int y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0;
  const double fy = y - y0;
  const uint8_t* r0 = g.ptr<uint8_t>(y0) + x0;
  const uint8_t* r1 = g.ptr<uint8_t>(y0 + 1) + x0;
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

inline bool inside(const cv::Mat& g, const Eigen::Vector2d& p, double margin) {
  return p.x() >= margin && p.y() >= margin && p.x() <= g.cols - 2 - margin &&
         p.y() <= g.rows - 2 - margin;
}

struct Line {
  Eigen::Vector2d normal;  // unit
  double offset = 0;       // normal . p = offset on the line
};

// Total least squares through pts[0..n), then once more without the points far off the first fit.
bool fitLine(const Eigen::Vector2d* pts, int n, Line& line) {
  std::array<uint8_t, kMaxEdgeSamples> keep{};
  keep.fill(1);
  int used = n;
  for (int pass = 0; pass < 2; ++pass) {
    if (used < 3) return false;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (int i = 0; i < n; ++i) {
      if (keep[static_cast<std::size_t>(i)] != 0) mean += pts[i];
    }
    mean /= used;
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (int i = 0; i < n; ++i) {
      if (keep[static_cast<std::size_t>(i)] == 0) continue;
      const Eigen::Vector2d d = pts[i] - mean;
      cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
    line.normal = es.eigenvectors().col(0);  // smallest eigenvalue: across the line
    line.offset = line.normal.dot(mean);
    if (pass == 1) break;
    // Drop samples caught by clutter or the code bits: more than 0.5 px or 3 sigma off.
    double sum2 = 0;
    for (int i = 0; i < n; ++i) {
      const double r = line.normal.dot(pts[i]) - line.offset;
      sum2 += r * r;
    }
    const double limit = std::max(0.5, 3.0 * std::sqrt(sum2 / n));
    used = 0;
    for (int i = 0; i < n; ++i) {
      const bool k = std::abs(line.normal.dot(pts[i]) - line.offset) <= limit;
      keep[static_cast<std::size_t>(i)] = k ? 1 : 0;
      used += k ? 1 : 0;
    }
    if (used == n) break;
  }
  return line.normal.allFinite() && std::isfinite(line.offset);
}

bool intersect(const Line& a, const Line& b, Eigen::Vector2d& p) {
  Eigen::Matrix2d m;
  m.row(0) = a.normal.transpose();
  m.row(1) = b.normal.transpose();
  const double det = m.determinant();
  if (!(std::abs(det) > 1e-3)) return false;  // near-parallel edges: no stable corner
  p = m.inverse() * Eigen::Vector2d(a.offset, b.offset);
  return p.allFinite();
}

// Position along `n` (from q) of the edge of the requested polarity within +-range, found by
// the largest gradient and then located by the area under the normalised profile, which is
// exact for a box-filtered step (each pixel the mean over its footprint). NaN if none.
double locateEdge(const cv::Mat& g, const Eigen::Vector2d& q, const Eigen::Vector2d& n,
                  double range, double window, double polarity) {
  constexpr double kCoarse = 0.5;
  const int steps = std::min(kMaxProfile - 1, static_cast<int>(std::ceil(2 * range / kCoarse)));
  std::array<double, kMaxProfile + 2> v{};
  for (int j = 0; j <= steps + 1; ++j) {
    const double s = -range + (j - 0.5) * kCoarse;  // half a step beyond each end
    const Eigen::Vector2d p = q + s * n;
    v[static_cast<std::size_t>(j)] = bilinear(g, p.x(), p.y());
  }
  int best = -1;
  double bestGrad = 0;
  for (int j = 0; j <= steps; ++j) {
    const double grad =
        polarity * (v[static_cast<std::size_t>(j + 1)] - v[static_cast<std::size_t>(j)]);
    if (grad > bestGrad) {
      bestGrad = grad;
      best = j;
    }
  }
  if (best < 0) return std::nan("");
  const double peak = -range + best * kCoarse;
  // Fine profile across the edge, +-window around the peak.
  constexpr double kFine = 0.25;
  const int fine = static_cast<int>(std::round(2 * window / kFine));
  if (fine < 4 || fine >= kMaxProfile) return std::nan("");
  std::array<double, kMaxProfile> f{};
  for (int j = 0; j <= fine; ++j) {
    const Eigen::Vector2d p = q + (peak - window + j * kFine) * n;
    f[static_cast<std::size_t>(j)] = bilinear(g, p.x(), p.y());
  }
  const double lo = 0.5 * (f[0] + f[1]);
  const double hi =
      0.5 * (f[static_cast<std::size_t>(fine)] + f[static_cast<std::size_t>(fine - 1)]);
  if (!(polarity * (hi - lo) >= kMinEdgeContrast)) return std::nan("");
  double area = 0;  // trapezoid integral of the profile normalised to 0 (lo) .. 1 (hi)
  for (int j = 0; j < fine; ++j) {
    const double a = (f[static_cast<std::size_t>(j)] - lo) / (hi - lo);
    const double b = (f[static_cast<std::size_t>(j + 1)] - lo) / (hi - lo);
    area += 0.5 * (a + b) * kFine;
  }
  const double edge = peak + window - area;
  if (!(std::abs(edge - peak) <= window)) return std::nan("");
  return edge;
}

// 3x3 homography taking the tag square's normalised coordinates ((-1, 1) .. tagCorner order)
// to pixels, from its four corners. Fixed-size solve: no allocation.
bool squareHomography(const std::array<Eigen::Vector2d, 4>& corners, Eigen::Matrix3d& h) {
  static constexpr double kSquare[4][2] = {{-1, 1}, {1, 1}, {1, -1}, {-1, -1}};
  Eigen::Matrix<double, 8, 8> a;
  Eigen::Matrix<double, 8, 1> b;
  for (int k = 0; k < 4; ++k) {
    const double x = kSquare[k][0];
    const double y = kSquare[k][1];
    const double u = corners[static_cast<std::size_t>(k)].x();
    const double v = corners[static_cast<std::size_t>(k)].y();
    a.row(2 * k) << x, y, 1, 0, 0, 0, -u * x, -u * y;
    a.row(2 * k + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y;
    b(2 * k) = u;
    b(2 * k + 1) = v;
  }
  const Eigen::Matrix<double, 8, 1> sol = a.partialPivLu().solve(b);
  if (!sol.allFinite()) return false;
  h << sol(0), sol(1), sol(2), sol(3), sol(4), sol(5), sol(6), sol(7), 1;
  return true;
}

}  // namespace

bool refineTagCorners(const cv::Mat& gray, const TagFamilyHandle& family,
                      const std::array<Eigen::Vector2d, 4>& predicted, double searchPx,
                      std::array<Eigen::Vector2d, 4>& refined) {
  if (gray.empty() || gray.type() != CV_8UC1) return false;
  const int wab = family.widthAtBorder();
  const Eigen::Vector2d centre = 0.25 * (predicted[0] + predicted[1] + predicted[2] + predicted[3]);
  // Normal families: black inside the square, white outside; reversed: the other way round.
  const double polarity = family.reversedBorder() ? -1.0 : 1.0;
  std::array<Line, 4> lines{};
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d a = predicted[static_cast<std::size_t>(k)];
    const Eigen::Vector2d b = predicted[static_cast<std::size_t>((k + 1) & 3)];
    const double length = (b - a).norm();
    if (!(length > 8)) return false;
    const Eigen::Vector2d d = (b - a) / length;
    Eigen::Vector2d n(d.y(), -d.x());
    if (n.dot(0.5 * (a + b) - centre) < 0) n = -n;  // outward
    // The ring on each side of the edge is one cell wide: the search and the edge's window
    // must stay inside it, or the next edge in (the code bits) would be found instead. The
    // cell that matters is the one across the edge: on a foreshortened tag the two neighbouring
    // edges are the short ones.
    const double across = 0.5 * ((a - predicted[static_cast<std::size_t>((k + 3) & 3)]).norm() +
                                 (b - predicted[static_cast<std::size_t>((k + 2) & 3)]).norm());
    const double cellPx = across / wab;
    const double range = std::min(searchPx, 0.8 * cellPx);
    const double window = std::clamp(0.6 * cellPx, 1.0, 2.5);
    if (!(range >= 1.0)) return false;
    // Keep clear of the corners: the prediction may be off along the edge too.
    const double clear = range + window + 1.0;
    const double usable = length - 2 * clear;
    if (!(usable >= 4)) return false;
    const int samples = std::clamp(static_cast<int>(usable), 4, kMaxEdgeSamples);
    // The whole search band must be inside the image: bilinear() does not check.
    const double reach = range + window + 1.0;
    if (!inside(gray, a + reach * n, 1) || !inside(gray, a - reach * n, 1) ||
        !inside(gray, b + reach * n, 1) || !inside(gray, b - reach * n, 1)) {
      return false;
    }
    std::array<Eigen::Vector2d, kMaxEdgeSamples> pts;
    int found = 0;
    for (int i = 0; i < samples; ++i) {
      const double t = clear + usable * (i + 0.5) / samples;
      const Eigen::Vector2d q = a + t * d;
      const double s = locateEdge(gray, q, n, range, window, polarity);
      if (std::isnan(s)) continue;
      pts[static_cast<std::size_t>(found++)] = q + s * n;
    }
    // Most of the edge must be there: a partly occluded tag goes to full detection.
    if (found < 3 || found * 4 < samples * 3) return false;
    if (!fitLine(pts.data(), found, lines[static_cast<std::size_t>(k)])) return false;
  }
  for (int k = 0; k < 4; ++k) {
    // Corner k closes edge k-1 (from corner k-1) and opens edge k.
    if (!intersect(lines[static_cast<std::size_t>((k + 3) & 3)], lines[static_cast<std::size_t>(k)],
                   refined[static_cast<std::size_t>(k)])) {
      return false;
    }
    if (!((refined[static_cast<std::size_t>(k)] - predicted[static_cast<std::size_t>(k)]).norm() <=
          2 * searchPx + 2)) {
      return false;
    }
  }
  return true;
}

int tagCodeMismatches(const cv::Mat& gray, const TagFamilyHandle& family, int id,
                      const std::array<Eigen::Vector2d, 4>& corners, double minContrast) {
  if (id < 0 || id >= family.idCount()) return -1;
  Eigen::Matrix3d h;
  if (!squareHomography(corners, h)) return -1;
  const int wab = family.widthAtBorder();
  // Cells to read: the square (black ring and bits) and, for the reversed families, the data
  // ring outside it. The white ring of normal families is not read: the paper may end there.
  const int start = (family.totalWidth() - wab) / 2;
  const int lo = family.reversedBorder() ? -start : 0;
  const int hi = family.reversedBorder() ? family.totalWidth() - start : wab;
  constexpr int kMaxCells = 12 * 12;
  std::array<double, kMaxCells> grey{};
  std::array<uint8_t, kMaxCells> white{};
  int cells = 0;
  double sum[2] = {0, 0};
  int count[2] = {0, 0};
  for (int cy = lo; cy < hi; ++cy) {
    for (int cx = lo; cx < hi; ++cx) {
      if (cells >= kMaxCells) return -1;
      double acc = 0;
      // Five points per cell, a quarter cell apart: tolerant of a slightly wrong prediction.
      static constexpr double kOff[5][2] = {{0, 0}, {-0.25, 0}, {0.25, 0}, {0, -0.25}, {0, 0.25}};
      for (const auto& o : kOff) {
        const double x = (cx + 0.5 + o[0]) / wab * 2 - 1;
        const double y = (cy + 0.5 + o[1]) / wab * 2 - 1;
        const Eigen::Vector3d p = h * Eigen::Vector3d(x, y, 1);
        if (!(p.z() > 0)) return -1;
        const double u = p.x() / p.z();
        const double v = p.y() / p.z();
        if (!(u >= 0 && v >= 0 && u <= gray.cols - 2 && v <= gray.rows - 2)) return -1;
        acc += bilinear(gray, u, v);
      }
      const bool w = family.cellWhite(id, cx, cy);
      grey[static_cast<std::size_t>(cells)] = acc / 5;
      white[static_cast<std::size_t>(cells)] = w ? 1 : 0;
      sum[w ? 1 : 0] += acc / 5;
      ++count[w ? 1 : 0];
      ++cells;
    }
  }
  if (count[0] == 0 || count[1] == 0) return -1;
  const double black = sum[0] / count[0];
  const double whiteMean = sum[1] / count[1];
  if (!(whiteMean - black >= minContrast)) return -1;
  const double threshold = 0.5 * (black + whiteMean);
  int wrong = 0;
  for (int i = 0; i < cells; ++i) {
    const bool seenWhite = grey[static_cast<std::size_t>(i)] > threshold;
    if (seenWhite != (white[static_cast<std::size_t>(i)] != 0)) ++wrong;
  }
  return wrong;
}

bool refineAndVerifyTag(const cv::Mat& gray, const TagFamilyHandle& family, int id,
                        const std::array<Eigen::Vector2d, 4>& seed, const AprilTagOptions& options,
                        std::array<Eigen::Vector2d, 4>& refined) {
  const double cellPx = tagCellPx(seed, family.widthAtBorder());
  if (!(cellPx >= 1.5)) return false;
  const double searchPx = 0.8 * cellPx;
  if (nearImageBorder(seed, gray.cols, gray.rows, options.borderMarginPx + searchPx + 4))
    return false;
  if (!refineTagCorners(gray, family, seed, searchPx, refined)) return false;
  if (nearImageBorder(refined, gray.cols, gray.rows, options.borderMarginPx)) return false;
  const int wrong =
      tagCodeMismatches(gray, family, id, refined, options.minWhiteBlackDiff + kMinCodeContrast);
  return wrong >= 0 && wrong <= options.maxHamming;
}

bool nearImageBorder(const std::array<Eigen::Vector2d, 4>& corners, int width, int height,
                     double marginPx) {
  for (const Eigen::Vector2d& c : corners) {
    if (!(c.x() >= marginPx && c.y() >= marginPx && c.x() <= width - 1 - marginPx &&
          c.y() <= height - 1 - marginPx)) {
      return true;
    }
  }
  return false;
}

Pose predictPose(const Pose& last, const Pose* previous) {
  if (previous == nullptr) return last;
  // Constant velocity, one frame ahead: T_next = T_last * (T_previous^-1 * T_last).
  return Pose::fromIsometry(last.isometry() * (previous->isometry().inverse() * last.isometry()));
}

Pose mirroredPlanarPose(const Pose& pose, const Eigen::Vector3d& centreTarget,
                        const Eigen::Vector3d& normalTarget) {
  const Eigen::Matrix3d r = pose.orientation.toRotationMatrix();
  const Eigen::Vector3d centre = r * centreTarget + pose.positionM;
  const Eigen::Vector3d v = centre.normalized();
  const Eigen::Vector3d n = (r * normalTarget).normalized();
  Eigen::Vector3d mirrored = 2 * n.dot(v) * v - n;
  // Near face-on the reflection is n itself: start from a tilt of ~10 degrees instead.
  if (mirrored.cross(n).norm() < std::sin(5.0 * std::numbers::pi / 180)) {
    Eigen::Vector3d axis = v.cross(Eigen::Vector3d::UnitX());
    if (axis.norm() < 1e-6) axis = v.cross(Eigen::Vector3d::UnitY());
    mirrored = Eigen::AngleAxisd(10.0 * std::numbers::pi / 180, axis.normalized()) * n;
  }
  // Keep the sign: the normal is reflected about the line of sight, not flipped through it.
  if (mirrored.dot(n) < 0) mirrored = -mirrored;
  const Eigen::Quaterniond turn = Eigen::Quaterniond::FromTwoVectors(n, mirrored);
  Pose out;
  out.orientation = (turn * pose.orientation).normalized();
  out.positionM = centre - out.orientation.toRotationMatrix() * centreTarget;
  return out;
}

int ippeSquareCandidates(const std::array<Eigen::Vector2d, 4>& normalised, double sizeM,
                         Pose out[4]) {
  std::vector<cv::Point3d> object(4);
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d c = tagCorner(k, sizeM);
    object[static_cast<std::size_t>(k)] = {c.x(), c.y(), c.z()};
  }
  std::vector<cv::Point2d> image(4);
  std::vector<cv::Mat> rvecs;
  std::vector<cv::Mat> tvecs;
  const cv::Matx33d k = cv::Matx33d::eye();
  int good = 0;
  for (int attempt = 0; attempt < 2; ++attempt) {
    // Turned: corner k fed as corner k+1. IPPE_SQUARE insists on its corner order, so the
    // square is turned by feeding the image points shifted; the solved pose T' maps tag corner
    // k onto image corner k+1, i.e. T' = T Rz(-90): T = T' Rz(90).
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector2d& p = normalised[static_cast<std::size_t>((c + attempt) & 3)];
      image[static_cast<std::size_t>(c)] = {p.x(), p.y()};
    }
    rvecs.clear();
    tvecs.clear();
    int solutions = 0;
    try {
      solutions = cv::solvePnPGeneric(object, image, k, cv::noArray(), rvecs, tvecs, false,
                                      cv::SOLVEPNP_IPPE_SQUARE);
    } catch (const cv::Exception&) {
      solutions = 0;
    }
    for (int s = 0; s < std::min(solutions, 2); ++s) {
      cv::Vec3d rv, tv;
      rvecs[static_cast<std::size_t>(s)].convertTo(rv, CV_64F);
      tvecs[static_cast<std::size_t>(s)].convertTo(tv, CV_64F);
      if (!(cv::norm(rv) <= std::numbers::pi + 1e-6) || !std::isfinite(cv::norm(tv))) continue;
      Pose p = Pose::fromRvecTvec(rv.val, tv.val);
      if (attempt == 1) {
        p.orientation = (p.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(
                                             std::numbers::pi / 2, Eigen::Vector3d::UnitZ())))
                            .normalized();
      }
      out[good++] = p;
    }
  }
  return good;
}

}  // namespace edgetrack
