// SPDX-License-Identifier: Apache-2.0
// Sub-pixel checkerboard corners from whole grid lines rather than one corner window at a time.
#include "tracker/grid_refiner.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include "tracker/distortion.h"
#include "tracker/edge_profile.h"

namespace edgetrack {
namespace {

using Homography = Eigen::Matrix3d;

// The band across an edge spans this part of the smallest square each way. Wide enough that a
// blurred edge (defocus, motion) has levelled off at the profile's ends, where its levels are
// read: at 0.3 the facing board at 0.675 m (squares of 6.9 px), defocused, had corners 0.03 px
// off, at 0.4 0.007 px. Narrow enough that the next parallel edge, a square away, stays out.
constexpr double kBandFraction = 0.4;
// The centroid's band: its whole-pixel window around the predicted line must not reach the next
// edge.
constexpr double kCentroidBandFraction = 0.3;
// Squares under this: nothing to gain, much to lose.
constexpr double kMinSquarePx = 3.3;

// Closest a profile across one grid line may come to the edge of a line crossing it.
constexpr double kCrossingClearancePx = 1.0;
// Most of a segment's length that may be left out at either end, and the narrowest band kept.
constexpr double kMaxSegmentMargin = 0.4;
constexpr double kMinBandPx = 1.0;

// Keeps the profiles across a segment (unit direction u, `length` px) clear of the lines crossing
// it at its ends (unit directions ca, cb). A profile of half-width h a distance d from the
// crossing, read along p, comes within d |u x c| - h |p x c| of the crossing line (u along the
// segment, c along the crossing line, both unit). Profiles along pixel columns on a sheared board,
// whose lines cross at 25 degrees, reach the crossing edge 4 px along the line; profiles along the
// crossing lines themselves only come near where the two ends' crossing lines differ. Widens the
// margin, then narrows the band; false when no band of kMinBandPx fits. `profile`: the unit
// direction of fine profiles (sampleSegmentFine); zero for whole-pixel bands along pixel columns or
// rows (sampleSegment).
bool clearOfCrossings(const cv::Point2d& u, double length, const cv::Point2d& ca,
                      const cv::Point2d& cb, const cv::Point2d& profile, double& margin,
                      double& band) {
  const bool fine = profile != cv::Point2d();
  const cv::Point2d p =
      fine ? profile : (std::abs(u.x) >= std::abs(u.y) ? cv::Point2d(0, 1) : cv::Point2d(1, 0));
  // The centroid's window is whole pixels around a rounded centre: up to ceil(h) + 0.5 away.
  const double reach = fine ? band : std::ceil(band) + 0.5;
  double sinC = 1, cosC = 0;  // the worse end: smallest |u x c| over largest |p x c|
  for (const cv::Point2d& c : {ca, cb}) {
    const double s = std::abs(u.cross(c));
    const double k = std::abs(p.cross(c));
    if ((kCrossingClearancePx + reach * k) / s > (kCrossingClearancePx + reach * cosC) / sinC) {
      sinC = s;
      cosC = k;
    }
  }
  if (!(sinC > 1e-3)) return false;
  margin = std::max(margin, (kCrossingClearancePx + reach * cosC) / (sinC * length));
  if (margin <= kMaxSegmentMargin) return true;
  margin = kMaxSegmentMargin;
  if (!(cosC > 1e-9)) return false;
  const double fits = (kMaxSegmentMargin * length * sinC - kCrossingClearancePx) / cosC;
  band = fine ? std::min(band, fits) : std::min(band, std::floor(fits - 0.5));
  return band >= kMinBandPx;
}

// Least-squares homography from grid coordinates (i, j) to image points with h33 = 1, both sides
// normalised (Hartley). The grid's centre maps near the image centroid, i.e. near the normalised
// origin, so h33 is far from 0 and fixing it loses nothing; an 8x8 LDLT is several times cheaper
// than the 9x9 eigen-decomposition of the homogeneous form, and the homography only places the
// sampling bands (the corners come from the fitted lines). Fixed-size maths: no allocation.
bool fitHomography(const std::vector<cv::Point2f>& image, int nx, int ny, Homography& h) {
  const int n = nx * ny;
  double mx = 0, my = 0;
  for (const cv::Point2f& p : image) {
    mx += p.x;
    my += p.y;
  }
  mx /= n;
  my /= n;
  double spread = 0;
  for (const cv::Point2f& p : image) {
    const double dx = p.x - mx, dy = p.y - my;
    spread += std::sqrt(dx * dx + dy * dy);  // not std::hypot: several times slower, no need
  }
  spread /= n;
  if (!(spread > 0)) return false;
  const double s = std::sqrt(2.0) / spread;
  // Grid coordinates are normalised the same way around the grid's centre.
  const double gx = 0.5 * (nx - 1), gy = 0.5 * (ny - 1);
  const double gs = std::sqrt(2.0) / std::max(1.0, 0.5 * std::hypot(gx, gy));
  using Matrix8 = Eigen::Matrix<double, 8, 8>;
  using Vector8 = Eigen::Matrix<double, 8, 1>;
  Matrix8 ata = Matrix8::Zero();
  Vector8 atb = Vector8::Zero();
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const cv::Point2f& p = image[static_cast<std::size_t>(j * nx + i)];
      const double x = (i - gx) * gs, y = (j - gy) * gs;
      const double u = (p.x - mx) * s, v = (p.y - my) * s;
      Vector8 r1, r2;
      r1 << x, y, 1, 0, 0, 0, -u * x, -u * y;
      r2 << 0, 0, 0, x, y, 1, -v * x, -v * y;
      ata.selfadjointView<Eigen::Lower>().rankUpdate(r1);
      ata.selfadjointView<Eigen::Lower>().rankUpdate(r2);
      atb += r1 * u + r2 * v;
    }
  }
  const Eigen::LDLT<Matrix8> ldlt(ata);  // reads the lower triangle only
  if (ldlt.info() != Eigen::Success) return false;
  const Vector8 e = ldlt.solve(atb);
  Homography hn;
  hn << e(0), e(1), e(2), e(3), e(4), e(5), e(6), e(7), 1;
  Homography tImageInverse, tGrid;
  tImageInverse << 1 / s, 0, mx, 0, 1 / s, my, 0, 0, 1;
  tGrid << gs, 0, -gs * gx, 0, gs, -gs * gy, 0, 0, 1;
  h = tImageInverse * hn * tGrid;
  return h.allFinite();
}

cv::Point2d apply(const Homography& h, double i, double j) {
  const Eigen::Vector3d p = h * Eigen::Vector3d(i, j, 1);
  return {p.x() / p.z(), p.y() / p.z()};
}

}  // namespace

GridRefiner::GridRefiner(int innerCornersX, int innerCornersY, const GridRefinerOptions& options)
    : nx_(innerCornersX), ny_(innerCornersY), options_(options) {
  // Longest line: nx + 1 segments, each at most a few hundred pixels long.
  samples_.reserve(4096);
  rows_.resize(static_cast<std::size_t>(ny_));
  cols_.resize(static_cast<std::size_t>(nx_));
  grid_.resize(static_cast<std::size_t>((nx_ + 2) * (ny_ + 2)));
  refined_.resize(static_cast<std::size_t>(nx_ * ny_));
  start_.resize(refined_.size());
}

int GridRefiner::sampleSegment(const cv::Mat& gray, cv::Point2d a, cv::Point2d b, double bandHalf,
                               double margin, int stride) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const bool alongColumns = std::abs(dx) >= std::abs(dy);  // the line is closer to horizontal
  // Walk the major axis (t), measure the edge along the minor axis (s) of each pixel column/row.
  const double t0 = alongColumns ? a.x : a.y, dt = alongColumns ? dx : dy;
  const double s0 = alongColumns ? a.y : a.x, ds = alongColumns ? dy : dx;
  if (std::abs(dt) < 1.0) return 0;
  const double tFrom = t0 + margin * dt, tTo = t0 + (1 - margin) * dt;
  const int first = static_cast<int>(std::ceil(std::min(tFrom, tTo)));
  const int last = static_cast<int>(std::floor(std::max(tFrom, tTo)));
  const int tLimit = alongColumns ? gray.cols : gray.rows;
  const int sLimit = alongColumns ? gray.rows : gray.cols;
  const int half = static_cast<int>(std::ceil(bandHalf));
  int added = 0;
  for (int t = std::max(first, 0); t <= std::min(last, tLimit - 1); t += stride) {
    const double sPred = s0 + (t - t0) * ds / dt;
    const int lo = static_cast<int>(std::lround(sPred)) - half;
    const int hi = static_cast<int>(std::lround(sPred)) + half;
    if (lo < 0 || hi >= sLimit) continue;
    // Never grow past the capacity reserved at construction: the frame path does not allocate.
    if (samples_.size() == samples_.capacity()) break;
    const auto at = [&](int s) -> double {
      return alongColumns ? gray.at<uint8_t>(s, t) : gray.at<uint8_t>(t, s);
    };
    const double step = at(hi) - at(lo);
    if (std::abs(step) < options_.minContrast) continue;
    double moment = 0, variation = 0;
    double prev = at(lo);
    for (int s = lo; s < hi; ++s) {
      const double next = at(s + 1);
      moment += (s + 0.5) * (next - prev);
      variation += std::abs(next - prev);
      prev = next;
    }
    // A profile that is not one monotonic step holds a second edge or a blemish: skip it.
    if (variation > 1.25 * std::abs(step)) continue;
    const double edge = moment / step;
    if (std::abs(edge - sPred) > bandHalf - 0.5) continue;
    samples_.push_back(alongColumns ? cv::Point2d(t, edge) : cv::Point2d(edge, t));
    ++added;
  }
  return added;
}

int GridRefiner::sampleSegmentFine(const cv::Mat& gray, cv::Point2d a, cv::Point2d b,
                                   cv::Point2d across, double bandHalf, double margin) {
  const Eigen::Vector2d pa(a.x, a.y);
  const Eigen::Vector2d d = Eigen::Vector2d(b.x, b.y) - pa;
  const double length = d.norm();
  if (length < 2.0) return 0;
  const Eigen::Vector2d along = d / length;
  const Eigen::Vector2d normal(across.x, across.y);  // not the normal on a sheared board
  // fineEdge re-centres by up to a pixel per pass: keep all it may read inside the image.
  const double reach = bandHalf + 2.5;
  const Eigen::Vector2d mid = pa + 0.5 * d;
  if (!insideForBilinear(gray, mid + reach * normal, 1) ||
      !insideForBilinear(gray, mid - reach * normal, 1)) {
    return 0;
  }
  // Which side is light: one read either side of the segment's middle decides for all of it.
  const Eigen::Vector2d plus = mid + bandHalf * normal;
  const Eigen::Vector2d minus = mid - bandHalf * normal;
  const double polarity =
      bilinear(gray, plus.x(), plus.y()) >= bilinear(gray, minus.x(), minus.y()) ? 1.0 : -1.0;
  int added = 0;
  // A pixel apart, centred on the segment: on squares of 4-5 px the span between the margins
  // is under 2 px, and starting at a whole pixel from the end could leave one sample where the
  // span holds two.
  const double span = (1 - 2 * margin) * length;
  if (span < 0) return 0;
  const double first = 0.5 * length - 0.5 * std::floor(span);
  for (double t = first; t <= 0.5 * length + 0.5 * span + 1e-9; t += 1.0) {
    if (samples_.size() == samples_.capacity()) break;  // the frame path does not allocate
    const Eigen::Vector2d q = pa + t * along;
    if (!insideForBilinear(gray, q + reach * normal, 1) ||
        !insideForBilinear(gray, q - reach * normal, 1)) {
      continue;
    }
    EdgeLevels levels;
    const double e = fineEdge(gray, q, normal, 0.0, bandHalf, polarity, 2, levels);
    if (!std::isfinite(e)) continue;
    const Eigen::Vector2d p = q + e * normal;
    samples_.emplace_back(p.x(), p.y());
    ++added;
  }
  return added;
}

bool GridRefiner::fitLine(std::size_t first, std::size_t last, Line& line, double& rms) const {
  const std::vector<cv::Point2d>& pts = samples_;
  const std::size_t n = last - first;
  if (n < 8) return false;
  double mx = 0, my = 0;
  for (std::size_t k = first; k < last; ++k) {
    mx += pts[k].x;
    my += pts[k].y;
  }
  mx /= n;
  my /= n;
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t k = first; k < last; ++k) {
    const double x = pts[k].x - mx, y = pts[k].y - my;
    sxx += x * x;
    sxy += x * y;
    syy += y * y;
  }
  // Total least squares: the normal is the eigenvector of the smaller eigenvalue. The 2x2
  // closed form: the iterative solver cost more than the sampling of a short line.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig;
  eig.computeDirect((Eigen::Matrix2d() << sxx, sxy, sxy, syy).finished());
  const Eigen::Vector2d normal = eig.eigenvectors().col(0);
  line.nx = normal.x();
  line.ny = normal.y();
  line.c = line.nx * mx + line.ny * my;
  rms = std::sqrt(std::max(0.0, eig.eigenvalues()(0)) / n);
  return std::isfinite(line.c);
}

double gridLineSpacing(const std::vector<cv::Point2f>& corners, int nx, int ny) {
  if (nx < 2 || ny < 2 || corners.size() != static_cast<std::size_t>(nx * ny)) return 0;
  double spacing = std::numeric_limits<double>::infinity();
  for (int j = 0; j + 1 < ny; ++j) {
    for (int i = 0; i + 1 < nx; ++i) {
      const cv::Point2f& p = corners[static_cast<std::size_t>(j * nx + i)];
      const cv::Point2d a = corners[static_cast<std::size_t>(j * nx + i + 1)] - p;
      const cv::Point2d b = corners[static_cast<std::size_t>((j + 1) * nx + i)] - p;
      const double longer = std::max(cv::norm(a), cv::norm(b));
      if (!(longer > 0)) return 0;
      spacing = std::min(spacing, std::abs(a.cross(b)) / longer);
    }
  }
  return spacing;
}

bool GridRefiner::refine(const cv::Mat& gray, const CameraModel& camera,
                         std::vector<cv::Point2f>& corners, GridRefinerReport* report,
                         double searchHalfWidthPx) {
  if (gray.type() != CV_8UC1 || corners.size() != refined_.size()) return false;
  const bool distorted = camera.hasDistortion();
  // Undistorted pixel coordinates: the pinhole image of the same camera.
  const auto undistortPixel = [&](const cv::Point2d& p) {
    const Eigen::Vector2d u = pinholePixel(camera, {p.x, p.y});
    return cv::Point2d(u.x(), u.y());
  };
  const auto distortPixel = [&](const cv::Point2d& p) {
    const Eigen::Vector2d d = lensPixel(camera, {p.x, p.y});
    return cv::Point2d(d.x(), d.y());
  };

  GridRefinerReport local;
  // The grid is a homography of the board only without distortion; with it, work undistorted.
  std::vector<cv::Point2f>& current = refined_;
  for (std::size_t n = 0; n < corners.size(); ++n) {
    current[n] = distorted ? cv::Point2f(undistortPixel(corners[n])) : corners[n];
  }
  std::copy(current.begin(), current.end(), start_.begin());  // for the shift check

  const double minSpacing = gridLineSpacing(current, nx_, ny_);
  const bool centred = options_.centredProfiles && minSpacing < options_.centredBelowPx;
  const double bandHalf = std::min(options_.bandHalfWidthPx,
                                   (centred ? kBandFraction : kCentroidBandFraction) * minSpacing);
  if (minSpacing < kMinSquarePx || bandHalf < 1.0) return false;
  // A wide first pass (tracking: the corners are only predicted) must still stay clear of the
  // next parallel edge, one square away.
  const double firstBand = std::clamp(searchHalfWidthPx, bandHalf, 0.45 * minSpacing);
  const double maxShift = std::max(options_.maxCornerShiftPx, firstBand);

  const auto gridIndex = [&](int i, int j) {
    return static_cast<std::size_t>((j + 1) * (nx_ + 2) + (i + 1));
  };
  // After a wide pass one narrow pass already lands within rounding of a second.
  const int passes = firstBand > bandHalf ? 2 : options_.passes;
  for (int pass = 0; pass < passes; ++pass) {
    const bool wide = pass == 0 && firstBand > bandHalf;
    const double band = wide ? firstBand : bandHalf;
    // Wide bands reach further along the line towards the crossing edges: sample less of it.
    const double margin = wide ? 0.35 : options_.segmentMargin;
    // The wide pass only re-centres the bands for the narrow one, which measures the corners:
    // every other pixel column is plenty for that and halves its cost.
    const int stride = wide ? 2 : 1;
    Homography h;
    if (!fitHomography(current, nx_, ny_, h)) return false;
    for (int j = -1; j <= ny_; ++j) {
      for (int i = -1; i <= nx_; ++i) {
        const cv::Point2d g = apply(h, i, j);
        grid_[gridIndex(i, j)] = distorted ? distortPixel(g) : g;  // back into the image
      }
    }
    local = GridRefinerReport{};
    const auto fit = [&](bool rowLine, int index, Line& line) {
      samples_.clear();
      const int segments = rowLine ? nx_ + 1 : ny_ + 1;
      double expected = 0;
      for (int s = -1; s + 1 < segments; ++s) {
        const cv::Point2d a = rowLine ? grid_[gridIndex(s, index)] : grid_[gridIndex(index, s)];
        const cv::Point2d b =
            rowLine ? grid_[gridIndex(s + 1, index)] : grid_[gridIndex(index, s + 1)];
        const bool fine = !wide && centred;
        // The grid lines crossing this one at either end.
        const cv::Point2d ca =
            rowLine ? grid_[gridIndex(s, index + 1)] - grid_[gridIndex(s, index - 1)]
                    : grid_[gridIndex(index + 1, s)] - grid_[gridIndex(index - 1, s)];
        const cv::Point2d cb =
            rowLine ? grid_[gridIndex(s + 1, index + 1)] - grid_[gridIndex(s + 1, index - 1)]
                    : grid_[gridIndex(index + 1, s + 1)] - grid_[gridIndex(index - 1, s + 1)];
        // Profiles run along the crossing lines rather than the normal: parallel to the edges
        // at the segment's ends, they never come closer to them, however sheared the board.
        // Their band is stretched to keep its width across the edge.
        const double la = cv::norm(ca), lb = cv::norm(cb), length = cv::norm(b - a);
        if (!(la > 0 && lb > 0 && length > 0)) continue;
        const cv::Point2d ua = ca / la, ub = cb / lb, u = (b - a) / length;
        double segMargin = margin;
        double segBand = band;
        cv::Point2d dir;  // zero: the centroid's pixel columns or rows
        if (fine) {
          dir = ua + ub;
          dir /= cv::norm(dir);
          segBand = band / std::max(std::abs(dir.cross(u)), 0.2);
        }
        if (!clearOfCrossings(u, length, ua, ub, dir, segMargin, segBand)) continue;
        if (fine) {
          sampleSegmentFine(gray, a, b, dir, segBand, segMargin);
        } else {
          sampleSegment(gray, a, b, segBand, segMargin, stride);
        }
        expected +=
            (1 - 2 * segMargin) * std::max(std::abs(b.x - a.x), std::abs(b.y - a.y)) / stride;
      }
      // A real grid line shows its edge along nearly all of its length; a line found on only
      // part of it is another edge (the board's outline, a neighbouring line) or a blemish.
      if (static_cast<double>(samples_.size()) < 0.6 * expected) return false;
      if (distorted) {
        for (cv::Point2d& p : samples_) p = undistortPixel(p);
      }
      double rms = 0;
      if (!fitLine(0, samples_.size(), line, rms)) return false;
      local.samples += static_cast<int>(samples_.size());
      local.worstLineRmsPx = std::max(local.worstLineRmsPx, rms);
      ++local.linesFitted;
      return rms < 0.5;
    };
    for (int j = 0; j < ny_; ++j) {
      if (!fit(true, j, rows_[static_cast<std::size_t>(j)])) return false;
    }
    for (int i = 0; i < nx_; ++i) {
      if (!fit(false, i, cols_[static_cast<std::size_t>(i)])) return false;
    }
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        const Line& r = rows_[static_cast<std::size_t>(j)];
        const Line& c = cols_[static_cast<std::size_t>(i)];
        const double det = r.nx * c.ny - r.ny * c.nx;
        if (std::abs(det) < 1e-6) return false;
        current[static_cast<std::size_t>(j * nx_ + i)] =
            cv::Point2f(static_cast<float>((r.c * c.ny - r.ny * c.c) / det),
                        static_cast<float>((r.nx * c.c - r.c * c.nx) / det));
      }
    }
  }
  for (std::size_t n = 0; n < current.size(); ++n) {
    local.maxShiftPx =
        std::max(local.maxShiftPx, static_cast<double>(cv::norm(current[n] - start_[n])));
  }
  if (report) *report = local;
  if (local.maxShiftPx > maxShift) return false;
  for (std::size_t n = 0; n < current.size(); ++n) {
    corners[n] = distorted ? cv::Point2f(distortPixel(current[n])) : current[n];
  }
  return true;
}

}  // namespace edgetrack
