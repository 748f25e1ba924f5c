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
#include "tracker/distortion.h"
#include "tracker/edge_profile.h"

namespace edgetrack {
namespace {

constexpr int kMaxEdgeSamples = 64;
struct Line {
  Eigen::Vector2d normal;  // unit
  double offset = 0;       // normal . p = offset on the line
};

// How well a fitted line is known: the samples' variance about it (px^2, n - 2 degrees of
// freedom), how many were kept, their mean and their spread along the line (sum of t^2 about
// the mean). The offset at the mean is then known to var / used, the angle to var / spread.
struct LineFit {
  double var = 0;
  int used = 0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  double spread = 0;
};

// Total least squares through pts[0..n), then once more without the points far off the first fit.
bool fitLine(const Eigen::Vector2d* pts, int n, Line& line, LineFit* fit = nullptr) {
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
    if (fit != nullptr) {
      fit->used = used;
      fit->mean = mean;
      fit->var = used > 2 ? std::max(0.0, es.eigenvalues()(0)) / (used - 2) : 0;
      fit->spread = std::max(0.0, es.eigenvalues()(1));
    }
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

// Position along `n` (from q) of the largest gradient of the requested polarity within
// +-range, on a half-pixel grid. NaN if there is none.
double coarseEdge(const cv::Mat& g, const Eigen::Vector2d& q, const Eigen::Vector2d& n,
                  double range, double polarity) {
  constexpr double kCoarse = 0.5;
  const int steps = std::min(kMaxEdgeProfile - 1, static_cast<int>(std::ceil(2 * range / kCoarse)));
  std::array<double, kMaxEdgeProfile + 2> v{};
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
  return -range + best * kCoarse;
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

// One edge sample of the tag's cell grid: where the edge was found (pixels, normalised by the
// solve's frame) and the grid line it lies on (tag square coordinate `b` of x (axis 0) or y).
struct GridSample {
  Eigen::Vector2d m;
  double b = 0;
  uint8_t axis = 0;
  uint8_t keep = 1;
};

constexpr int kMaxGridSamples = 768;  // ~70 KB of stack in all; near tags are thinned
constexpr int kMaxGridCells = 12;     // cells across a pattern (tagStandard41h12: 9; 36h11: 10)
constexpr int kMaxSamplesPerRun = 32;
// Tags whose cells are smaller than this (pixels) get the whole-grid fit: 50 mm at ~0.8 m on.
constexpr double kGridMaxCellPx = 7.0;

Eigen::Vector2d applyH(const Eigen::Matrix3d& h, double x, double y) {
  const Eigen::Vector3d p = h * Eigen::Vector3d(x, y, 1);
  return p.head<2>() / p.z();
}

}  // namespace

bool refineTagGrid(const cv::Mat& gray, const TagFamilyHandle& family, int id,
                   const CameraModel& camera, std::array<Eigen::Vector2d, 4>& corners) {
  if (gray.empty() || gray.type() != CV_8UC1 || id < 0 || id >= family.idCount()) return false;
  // The grid is a homography of the undistorted (pinhole) image: fit there, sample the image
  // through the lens model.
  const auto toPinhole = [&](const Eigen::Vector2d& p) { return pinholePixel(camera, p); };
  const auto toImage = [&](const Eigen::Vector2d& u) { return lensPixel(camera, u); };
  std::array<Eigen::Vector2d, 4> pinhole;
  for (std::size_t k = 0; k < 4; ++k) pinhole[k] = toPinhole(corners[k]);
  Eigen::Matrix3d h;
  if (!squareHomography(pinhole, h)) return false;
  const int wab = family.widthAtBorder();
  const int tw = family.totalWidth();
  const int start = (tw - wab) / 2;
  // The whole printed pattern: for normal families the white ring is its outermost ring; what
  // lies beyond (paper or not) is never used.
  const int cLo = -start;
  const int cHi = tw - start;  // exclusive
  if (tw > kMaxGridCells) return false;
  std::array<uint8_t, kMaxGridCells * kMaxGridCells> white{};
  for (int cy = cLo; cy < cHi; ++cy) {
    for (int cx = cLo; cx < cHi; ++cx) {
      white[static_cast<std::size_t>((cy - cLo) * kMaxGridCells + (cx - cLo))] =
          family.cellWhite(id, cx, cy) ? 1 : 0;
    }
  }
  const auto isWhite = [&](int cx, int cy) {
    return white[static_cast<std::size_t>((cy - cLo) * kMaxGridCells + (cx - cLo))] != 0;
  };
  const double unit = 2.0 / wab;  // one cell in square coordinates
  // Normalised pixels for the solve: centred on the tag, about +-1 across it.
  const Eigen::Vector2d centre = 0.25 * (pinhole[0] + pinhole[1] + pinhole[2] + pinhole[3]);
  const double scale = 0.25 * ((pinhole[1] - pinhole[0]).norm() + (pinhole[2] - pinhole[1]).norm() +
                               (pinhole[3] - pinhole[2]).norm() + (pinhole[0] - pinhole[3]).norm());
  if (!(scale > 8)) return false;
  const double half = 0.5 * scale;

  std::array<GridSample, kMaxGridSamples> samples;
  std::array<double, kMaxGridSamples> offsets{};
  std::array<Eigen::Vector2d, kMaxGridSamples> bases;
  std::array<Eigen::Vector2d, kMaxGridSamples> normals;
  std::array<double, kMaxGridSamples> windows{};
  std::array<int8_t, kMaxGridSamples> polarities{};
  int count = 0;
  // Every boundary between two cells of different colour, both inside the pattern, taken as
  // runs: consecutive cell sides on one grid line with the same colours either side are one
  // straight edge, sampled all along except near its two ends, where the cells beyond the run
  // blur in (a defocus and a motion blur together reach ~2 px).
  // Two passes: the first counts the samples the runs want, the second thins them evenly when a
  // near tag wants more than the fixed storage holds (so both axes keep their share).
  constexpr double kRunEndMarginPx = 2.0;
  int wanted = 0;
  std::array<int, 2> perAxis{};
  for (int pass = 0; pass < 2; ++pass) {
    for (int axis = 0; axis < 2; ++axis) {
      for (int i = cLo + 1; i < cHi; ++i) {  // the line between cells i-1 and i
        const double b = -1 + i * unit;
        const auto at = [&](double across, double along) {  // in the image
          return toImage(axis == 0 ? applyH(h, across, along) : applyH(h, along, across));
        };
        const auto colours = [&](int j) {  // 0: same colour; 1: white after; 2: white before
          const bool before = axis == 0 ? isWhite(i - 1, j) : isWhite(j, i - 1);
          const bool after = axis == 0 ? isWhite(i, j) : isWhite(j, i);
          return before == after ? 0 : (after ? 1 : 2);
        };
        for (int j = cLo; j < cHi;) {
          const int kind = colours(j);
          int end = j + 1;
          while (end < cHi && colours(end) == kind) ++end;
          const int first = j;
          j = end;
          if (kind == 0) continue;
          const double a0 = -1 + first * unit;
          const double a1 = -1 + end * unit;
          const Eigen::Vector2d e0 = at(b, a0);
          const Eigen::Vector2d e1 = at(b, a1);
          const double length = (e1 - e0).norm();
          // The two cells either side, measured across: the window must stay inside them.
          const double mid = 0.5 * (a0 + a1);
          const Eigen::Vector2d pm = at(b, mid);
          const double cellAcross =
              std::min((at(b - unit, mid) - pm).norm(), (at(b + unit, mid) - pm).norm());
          if (!(cellAcross >= 3.0)) continue;
          const double window = std::clamp(0.45 * cellAcross, 1.0, 2.5);
          // Cell corners blur further in on larger cells (the renderer's and a real lens's blur
          // scale with the image of the cell): keep a third of a cell clear, at least 2 px.
          const double endMargin = std::max(kRunEndMarginPx, length / (end - first) / 3);
          const double usable = length - 2 * endMargin;
          if (!(usable > 0.5)) continue;
          int n = std::clamp(static_cast<int>(usable), 1, kMaxSamplesPerRun);
          if (pass == 0) {
            wanted += n;
            continue;
          }
          if (wanted > kMaxGridSamples) n = std::max(1, n * kMaxGridSamples / wanted);
          for (int k = 0; k < n && count < kMaxGridSamples; ++k) {
            const double along = a0 + (a1 - a0) * (endMargin + usable * (k + 0.5) / n) / length;
            const Eigen::Vector2d p = at(b, along);
            Eigen::Vector2d t = at(b, along + 0.01 * unit) - at(b, along - 0.01 * unit);
            if (!(t.norm() > 0)) continue;
            t.normalize();
            Eigen::Vector2d nrm(t.y(), -t.x());
            if (nrm.dot(at(b + 0.01 * unit, along) - p) < 0) nrm = -nrm;  // towards cell i
            if (!insideForBilinear(gray, p + (window + 3.5) * nrm, 1) ||
                !insideForBilinear(gray, p - (window + 3.5) * nrm, 1)) {
              continue;
            }
            const auto c = static_cast<std::size_t>(count);
            bases[c] = p;
            normals[c] = nrm;
            windows[c] = window;
            polarities[c] = kind == 1 ? 1 : -1;  // grey rises towards cell i when it is white
            samples[c].b = b;
            samples[c].axis = static_cast<uint8_t>(axis);
            ++perAxis[static_cast<std::size_t>(axis)];
            ++count;
          }
        }
      }
    }
  }
  if (perAxis[0] < 8 || perAxis[1] < 8) return false;
  // First round: each sample with its own levels. Then the dark and the bright level as planes
  // over the tag (lighting, vignetting and the lens's change of pixel area grade them across
  // it: at the frame's edge a mean level moved edges by 0.08 px), which carry far less noise
  // than the two pixels' worth each sample reads at its window's ends.
  Eigen::Matrix3d darkA = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d brightA = Eigen::Matrix3d::Zero();
  Eigen::Vector3d darkB = Eigen::Vector3d::Zero();
  Eigen::Vector3d brightB = Eigen::Vector3d::Zero();
  int measured = 0;
  for (int i = 0; i < count; ++i) {
    const auto c = static_cast<std::size_t>(i);
    EdgeLevels levels;
    const double s =
        fineEdge(gray, bases[c], normals[c], 0.0, windows[c], polarities[c], 3, levels);
    samples[c].keep = std::isnan(s) ? 0 : 1;
    if (samples[c].keep == 0) continue;
    offsets[c] = s;
    const Eigen::Vector3d x(1, (bases[c].x() - centre.x()) / half,
                            (bases[c].y() - centre.y()) / half);
    const double dark = polarities[c] > 0 ? levels.lo : levels.hi;
    const double bright = polarities[c] > 0 ? levels.hi : levels.lo;
    darkA += x * x.transpose();
    darkB += x * dark;
    brightA += x * x.transpose();
    brightB += x * bright;
    ++measured;
  }
  if (measured < 16) return false;
  const Eigen::Vector3d darkPlane = darkA.ldlt().solve(darkB);
  const Eigen::Vector3d brightPlane = brightA.ldlt().solve(brightB);
  if (!darkPlane.allFinite() || !brightPlane.allFinite()) return false;
  int used = 0;
  for (int i = 0; i < count; ++i) {
    const auto c = static_cast<std::size_t>(i);
    if (samples[c].keep == 0) continue;
    const Eigen::Vector3d x(1, (bases[c].x() - centre.x()) / half,
                            (bases[c].y() - centre.y()) / half);
    const double dark = darkPlane.dot(x);
    const double bright = brightPlane.dot(x);
    EdgeLevels shared;
    shared.fixed = true;
    shared.lo = polarities[c] > 0 ? dark : bright;
    shared.hi = polarities[c] > 0 ? bright : dark;
    const double s =
        fineEdge(gray, bases[c], normals[c], offsets[c], windows[c], polarities[c], 2, shared);
    if (std::isnan(s) || !(std::abs(s) <= 1.0)) {
      samples[c].keep = 0;
      continue;
    }
    samples[c].m = (toPinhole(bases[c] + s * normals[c]) - centre) / half;
    ++used;
  }
  if (used < 16) return false;

  // G maps normalised pixels to square coordinates (g33 = 1). Each sample says its grid
  // coordinate is b: (g1 - b g3) . m = 0, linear in G; weighted by 1 / (g3 . m)^2 it is the
  // error in square coordinates, so the solve is re-weighted from the last estimate.
  Eigen::Matrix3d toNorm;
  toNorm << 1 / half, 0, -centre.x() / half, 0, 1 / half, -centre.y() / half, 0, 0, 1;
  Eigen::Matrix3d g = (toNorm * h).inverse();
  if (!g.allFinite() || std::abs(g(2, 2)) < 1e-12) return false;
  g /= g(2, 2);
  for (int iteration = 0; iteration < 4; ++iteration) {
    Eigen::Matrix<double, 8, 8> ata = Eigen::Matrix<double, 8, 8>::Zero();
    Eigen::Matrix<double, 8, 1> atb = Eigen::Matrix<double, 8, 1>::Zero();
    for (int i = 0; i < count; ++i) {
      const GridSample& q = samples[static_cast<std::size_t>(i)];
      if (q.keep == 0) continue;
      const double w3 = g(2, 0) * q.m.x() + g(2, 1) * q.m.y() + 1;
      if (!(std::abs(w3) > 1e-9)) return false;
      Eigen::Matrix<double, 8, 1> row;
      if (q.axis == 0) {
        row << q.m.x(), q.m.y(), 1, 0, 0, 0, -q.b * q.m.x(), -q.b * q.m.y();
      } else {
        row << 0, 0, 0, q.m.x(), q.m.y(), 1, -q.b * q.m.x(), -q.b * q.m.y();
      }
      const double w = 1 / (w3 * w3);
      ata += w * row * row.transpose();
      atb += w * row * q.b;
    }
    const Eigen::Matrix<double, 8, 1> sol = ata.ldlt().solve(atb);
    if (!sol.allFinite()) return false;
    g << sol(0), sol(1), sol(2), sol(3), sol(4), sol(5), sol(6), sol(7), 1;
    if (iteration == 1) {
      // Drop samples far off the grid (a blemish, a bit misread by blur): residuals in pixels.
      double sum2 = 0;
      int n = 0;
      std::array<double, kMaxGridSamples> r{};
      for (int i = 0; i < count; ++i) {
        const auto c = static_cast<std::size_t>(i);
        const GridSample& q = samples[c];
        if (q.keep == 0) continue;
        const Eigen::Vector3d t = g * Eigen::Vector3d(q.m.x(), q.m.y(), 1);
        const double coord = (q.axis == 0 ? t.x() : t.y()) / t.z();
        r[c] = (coord - q.b) * 0.5 * scale;  // square units -> pixels, roughly
        sum2 += r[c] * r[c];
        ++n;
      }
      const double limit = std::max(0.3, 3.0 * std::sqrt(sum2 / std::max(n, 1)));
      for (int i = 0; i < count; ++i) {
        const auto c = static_cast<std::size_t>(i);
        if (samples[c].keep != 0 && std::abs(r[c]) > limit) samples[c].keep = 0;
      }
    }
  }
  const Eigen::Matrix3d hNew = toNorm.inverse() * g.inverse();
  static constexpr double kSquare[4][2] = {{-1, 1}, {1, 1}, {1, -1}, {-1, -1}};
  std::array<Eigen::Vector2d, 4> out;
  for (int k = 0; k < 4; ++k) {
    out[static_cast<std::size_t>(k)] = toImage(applyH(hNew, kSquare[k][0], kSquare[k][1]));
    if (!out[static_cast<std::size_t>(k)].allFinite()) return false;
    // The outer edges put the corners within a few hundredths of a pixel already.
    if (!((out[static_cast<std::size_t>(k)] - corners[static_cast<std::size_t>(k)]).norm() <= 0.5))
      return false;
  }
  corners = out;
  return true;
}

bool refineTagCorners(const cv::Mat& gray, const TagFamilyHandle& family,
                      const std::array<Eigen::Vector2d, 4>& predicted, double searchPx,
                      std::array<Eigen::Vector2d, 4>& refined, const CameraModel* camera,
                      TagCornerCovariance* covariance) {
  if (covariance != nullptr) covariance->valid = false;
  // Under lens distortion the edges are straight only in the undistorted image: the samples are
  // fitted there and the corners distorted back.
  const bool distorted = camera != nullptr && camera->hasDistortion();
  if (gray.empty() || gray.type() != CV_8UC1) return false;
  const int wab = family.widthAtBorder();
  const Eigen::Vector2d centre = 0.25 * (predicted[0] + predicted[1] + predicted[2] + predicted[3]);
  // Normal families: black inside the square, white outside; reversed: the other way round.
  const double polarity = family.reversedBorder() ? -1.0 : 1.0;
  std::array<Line, 4> lines{};
  std::array<LineFit, 4> fits{};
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
    const double reach = range + window + 2.5;  // fineEdge moves up to 2 px off the peak
    if (!insideForBilinear(gray, a + reach * n, 1) || !insideForBilinear(gray, a - reach * n, 1) ||
        !insideForBilinear(gray, b + reach * n, 1) || !insideForBilinear(gray, b - reach * n, 1)) {
      return false;
    }
    std::array<Eigen::Vector2d, kMaxEdgeSamples> pts;
    int found = 0;
    for (int i = 0; i < samples; ++i) {
      const double t = clear + usable * (i + 0.5) / samples;
      const Eigen::Vector2d q = a + t * d;
      const double peak = coarseEdge(gray, q, n, range, polarity);
      if (std::isnan(peak)) continue;
      EdgeLevels levels;
      const double s = fineEdge(gray, q, n, peak, window, polarity, 2, levels);
      if (std::isnan(s)) continue;
      pts[static_cast<std::size_t>(found++)] = q + s * n;
    }
    // Most of the edge must be there: a partly occluded tag goes to full detection.
    if (found < 3 || found * 4 < samples * 3) return false;
    if (distorted) {
      for (int i = 0; i < found; ++i) {
        pts[static_cast<std::size_t>(i)] = pinholePixel(*camera, pts[static_cast<std::size_t>(i)]);
      }
    }
    if (!fitLine(pts.data(), found, lines[static_cast<std::size_t>(k)],
                 &fits[static_cast<std::size_t>(k)])) {
      return false;
    }
  }
  // Corner k closes edge k-1 (from corner k-1) and opens edge k.
  const auto intersections = [](const std::array<Line, 4>& l, std::array<Eigen::Vector2d, 4>& c) {
    for (int k = 0; k < 4; ++k) {
      if (!intersect(l[static_cast<std::size_t>((k + 3) & 3)], l[static_cast<std::size_t>(k)],
                     c[static_cast<std::size_t>(k)])) {
        return false;
      }
    }
    return true;
  };
  const auto toImage = [&](const Eigen::Vector2d& c) {
    return distorted ? lensPixel(*camera, c) : c;
  };
  std::array<Eigen::Vector2d, 4> straight;  // where the lines meet, undistorted
  if (!intersections(lines, straight)) return false;
  for (int k = 0; k < 4; ++k) {
    refined[static_cast<std::size_t>(k)] = toImage(straight[static_cast<std::size_t>(k)]);
    if (!((refined[static_cast<std::size_t>(k)] - predicted[static_cast<std::size_t>(k)]).norm() <=
          2 * searchPx + 2)) {
      return false;
    }
  }
  if (covariance != nullptr) {
    // The corners' covariance from the four lines': each line's offset at its samples' mean
    // (var / used) and its angle about that mean (var / spread), independent, carried into the
    // corners in the image by the intersections and the distortion (a small step of each).
    Eigen::Matrix<double, 8, 8> jacobian;
    Eigen::Matrix<double, 8, 1> variances;
    for (int k = 0; k < 4; ++k) {
      const LineFit& f = fits[static_cast<std::size_t>(k)];
      if (!(f.used > 2 && f.spread > 0)) return true;  // no covariance; the corners stand
      for (int param = 0; param < 2; ++param) {
        constexpr double kStep = 1e-4;  // px, or rad
        std::array<Line, 4> moved = lines;
        Line& m = moved[static_cast<std::size_t>(k)];
        if (param == 0) {
          m.offset += kStep;
        } else {
          m.normal = Eigen::Rotation2Dd(kStep) * m.normal;
          m.offset = m.normal.dot(f.mean);
        }
        std::array<Eigen::Vector2d, 4> c;
        if (!intersections(moved, c)) return true;
        for (int i = 0; i < 4; ++i) {
          jacobian.block<2, 1>(2 * i, 2 * k + param) =
              (toImage(c[static_cast<std::size_t>(i)]) - refined[static_cast<std::size_t>(i)]) /
              kStep;
        }
        variances(2 * k + param) = param == 0 ? f.var / f.used : f.var / f.spread;
      }
    }
    covariance->c = jacobian * variances.asDiagonal() * jacobian.transpose();
    covariance->valid = covariance->c.allFinite();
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

bool refineAndVerifyTag(const cv::Mat& gray, const CameraModel& camera,
                        const TagFamilyHandle& family, int id,
                        const std::array<Eigen::Vector2d, 4>& seed, const AprilTagOptions& options,
                        std::array<Eigen::Vector2d, 4>& refined, TagCornerCovariance* covariance) {
  if (covariance != nullptr) covariance->valid = false;
  const double cellPx = tagCellPx(seed, family.widthAtBorder());
  if (!(cellPx >= 1.5)) return false;
  const double searchPx = 0.8 * cellPx;
  if (nearImageBorder(seed, gray.cols, gray.rows, options.borderMarginPx + searchPx + 4))
    return false;
  // Small tags take their corners from the cell grid (below): no four-edge covariance for them.
  const bool small = cellPx < kGridMaxCellPx;
  if (!refineTagCorners(gray, family, seed, searchPx, refined, &camera,
                        small ? nullptr : covariance)) {
    return false;
  }
  if (nearImageBorder(refined, gray.cols, gray.rows, options.borderMarginPx)) return false;
  const int wrong =
      tagCodeMismatches(gray, family, id, refined, options.minWhiteBlackDiff + kMinCodeContrast);
  if (!(wrong >= 0 && wrong <= options.maxHamming)) return false;
  // The code read right, so every cell's colour is known: on small tags, where the four outer
  // edges are short and noise dominates, fit the whole cell grid (at 1 m a 50 mm tag's position
  // error under the realistic camera went from 0.9 to 0.5 mm). On larger cells the outer edges
  // are already good to a few thousandths of a pixel, and the inner edges of a tilted tag agreed
  // with them only to ~0.01 px on rendered cubes, which cost up to 0.4 degree: not worth it.
  // On a small tag the corners come from the grid, which are not the four lines', or, where
  // the grid fails, from short edges whose pose the planar ambiguity dominates: the test bed
  // found that covariance off by tens of sigma (docs/ACCURACY.md, covariance). Unknown, then.
  if (small) refineTagGrid(gray, family, id, camera, refined);
  return true;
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
  // A square seen exactly face-on makes OpenCV 4.6's IPPE return NaN (its tilt direction is
  // 0/0); the exact corners of a rendered tag at the image centre do that. Then it is solved
  // again with the corners moved by a millionth (~0.001 px): the candidates are only starts,
  // refined against the real corners afterwards.
  static constexpr double kJitter[4][2] = {{1e-6, 0}, {0, 1e-6}, {0, 0}, {-1e-6, 0}};
  for (int attempt = 0; attempt < 8 && (attempt < 4 || good == 0); ++attempt) {
    const bool jitter = attempt >= 4;
    // Turned: corner k fed as corner k+1. IPPE_SQUARE insists on its corner order, so the
    // square is turned by feeding the image points shifted; the solved pose T' maps tag corner
    // k onto image corner k+1, i.e. T' = T Rz(-90): T = T' Rz(90).
    // Half over (attempts 2, 3): corner k fed as corner 3-k, i.e. the tag's y axis flipped and,
    // to stay a rotation, its z axis too: T' = T Rx(180), so T = T' Rx(180).
    const bool turned = (attempt & 1) != 0;
    const bool halfOver = (attempt & 2) != 0;
    for (int c = 0; c < 4; ++c) {
      const int fed = (c + (turned ? 1 : 0)) & 3;
      const int corner = halfOver ? 3 - fed : fed;
      const Eigen::Vector2d& p = normalised[static_cast<std::size_t>(corner)];
      const double dx = jitter ? kJitter[corner][0] : 0.0;
      const double dy = jitter ? kJitter[corner][1] : 0.0;
      image[static_cast<std::size_t>(c)] = {p.x() + dx, p.y() + dy};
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
    for (int s = 0; s < std::min(solutions, 2) && good < kMaxIppeCandidates; ++s) {
      cv::Vec3d rv, tv;
      rvecs[static_cast<std::size_t>(s)].convertTo(rv, CV_64F);
      tvecs[static_cast<std::size_t>(s)].convertTo(tv, CV_64F);
      if (!(cv::norm(rv) <= std::numbers::pi + 1e-6) || !std::isfinite(cv::norm(tv))) continue;
      Pose p = Pose::fromRvecTvec(rv.val, tv.val);
      // T = T' Rz(90) (turned), T' Rx(180) (half over), T' Rz(90) Rx(180) (both).
      Eigen::Quaterniond fix = Eigen::Quaterniond::Identity();
      if (turned) fix = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ());
      if (halfOver) fix = fix * Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX());
      p.orientation = (p.orientation * fix).normalized();
      out[good++] = p;
    }
  }
  return good;
}

}  // namespace edgetrack
