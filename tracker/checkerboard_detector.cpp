// SPDX-License-Identifier: Apache-2.0
// Finds a checkerboard's inner corners in a gray frame: saddle points grown into the board's grid.
#include "tracker/checkerboard_detector.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <opencv2/imgproc.hpp>

namespace edgetrack {
namespace {

// The per-pixel loops (blur, saddle response) are integer arithmetic, so a build for x86-64's
// baseline (SSE2, no 32-bit vector multiply) leaves them half scalar; with an AVX2 clone chosen
// at load time they run at about half the instructions (docs/BENCHMARKS.md), with the same
// results bit for bit. Elsewhere (aarch64's NEON is baseline) the one build serves.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define EDGETRACK_PIXEL_LOOPS __attribute__((target_clones("avx2", "default")))
#else
#define EDGETRACK_PIXEL_LOOPS
#endif

// Rows between two looks at the SearchStop: ~0.1 ms of a 1080p pass.
constexpr int kStopCheckRows = 32;
// Pixels of a response row whose maximum is kept (blockMax_): under sensor noise nearly every
// row has some response over the threshold but few of its pixels do, and the scan for maxima
// passes over blocks whose maximum is under it.
constexpr int kScanBlock = 32;
// Side of the cells junctions are binned in for neighbour queries, pixels.
constexpr int kBinPx = 16;
// Nearest junctions of a seed among which its two grid steps are looked for.
constexpr int kSeedNeighbours = 8;
// Prediction error accepted, as a fraction of the step predicted from.
constexpr float kReach = 0.3f;
// A grid neighbour's response is at least this fraction of the junction it is reached from.
// Along the board's edges sensor noise makes weak saddles (the edge's curvature times the
// noise's), ~10 times under the junctions' responses; the board's own junctions differ from
// their neighbours by far less, even under side light.
constexpr float kNeighbourResponse = 0.5f;

// The response is 16 (dxy^2 - dxx dyy) in the integer stencils below (dxy counted 4 times).
constexpr int kResponseScale = 16;

}  // namespace

CheckerboardDetector::CheckerboardDetector(int innerCornersX, int innerCornersY,
                                           const CheckerboardDetectorOptions& options)
    : nx_(innerCornersX),
      ny_(innerCornersY),
      options_(options),
      gridHalf_(std::max(innerCornersX, innerCornersY) + 2) {
  const auto side = static_cast<std::size_t>(2 * gridHalf_ + 1);
  grid_.assign(side * side, -1);
  queue_.reserve(side * side);
  junctions_.reserve(2 * static_cast<std::size_t>(options_.maxJunctions));
  seeds_.reserve(static_cast<std::size_t>(options_.maxJunctions));
  binOrder_.reserve(2 * static_cast<std::size_t>(options_.maxJunctions));
}

DetectStatus CheckerboardDetector::detect(const cv::Mat& gray, std::vector<cv::Point2f>& corners,
                                          const SearchStop& stop) {
  corners.clear();
  if (gray.empty() || gray.type() != CV_8UC1 || gray.cols < 16 || gray.rows < 16) {
    return DetectStatus::kNotFound;
  }
  // The half-size pass first: a quarter of the pixels, and the board's squares over ~8 px of the
  // frame (the 5 mm board nearer than ~0.6 m on a 1080p, 60-degree camera) are found there.
  if (gray.cols >= 64 && gray.rows >= 64) {
    // Each half-size pixel the mean of a 2 x 2 block, rounded (OpenCV's exact 2:1 area path).
    half_.create(gray.rows / 2, gray.cols / 2, CV_8UC1);
    cv::resize(gray(cv::Rect(0, 0, 2 * half_.cols, 2 * half_.rows)), half_, half_.size(), 0, 0,
               cv::INTER_AREA);
    // Half-size pixel x covers frame pixels 2x and 2x + 1: its centre is at 2x + 0.5.
    const DetectStatus s = detectAt(half_, 2.0f, 0.5f, corners, stop);
    if (s != DetectStatus::kNotFound) return s;
  }
  return detectAt(gray, 1.0f, 0.0f, corners, stop);
}

DetectStatus CheckerboardDetector::detectAt(const cv::Mat& image, float scale, float offset,
                                            std::vector<cv::Point2f>& corners,
                                            const SearchStop& stop) {
  if (!findJunctions(image, stop)) return DetectStatus::kCancelled;
  if (junctions_.size() < static_cast<std::size_t>(nx_ * ny_)) return DetectStatus::kNotFound;
  indexJunctions(image.cols, image.rows);
  seeds_.clear();
  for (int k = 0; k < static_cast<int>(junctions_.size()); ++k) seeds_.push_back(k);
  // Point-symmetric junctions first (a clutter-filled frame has hundreds of stronger L-shaped
  // corners, which would use up the seeds), each kind strongest first.
  std::sort(seeds_.begin(), seeds_.end(), [&](int a, int b) {
    const Junction& p = junctions_[static_cast<std::size_t>(a)];
    const Junction& q = junctions_[static_cast<std::size_t>(b)];
    if (p.symmetric != q.symmetric) return p.symmetric;
    return p.response > q.response;
  });
  int tried = 0;
  for (int seed : seeds_) {
    if (tried >= options_.maxSeeds) break;
    if (junctions_[static_cast<std::size_t>(seed)].used) continue;
    if (stop.reached()) return DetectStatus::kCancelled;
    ++tried;
    if (growFrom(seed, stop)) {
      extract(corners);
      for (cv::Point2f& c : corners) c = cv::Point2f(scale * c.x + offset, scale * c.y + offset);
      return DetectStatus::kFound;
    }
  }
  return DetectStatus::kNotFound;
}

EDGETRACK_PIXEL_LOOPS
bool CheckerboardDetector::findJunctions(const cv::Mat& image, const SearchStop& stop) {
  const int cols = image.cols;
  const int rows = image.rows;
  // The 3 x 3 binomial (a Gaussian of sigma ~0.85 px): the Hessian of the raw image is noise.
  blurred_.create(rows, cols, CV_8UC1);
  columnSums_.resize(static_cast<std::size_t>(cols));
  for (int y = 0; y < rows; ++y) {
    const uint8_t* r0 = image.ptr<uint8_t>(std::max(y - 1, 0));
    const uint8_t* r1 = image.ptr<uint8_t>(y);
    const uint8_t* r2 = image.ptr<uint8_t>(std::min(y + 1, rows - 1));
    uint16_t* cs = columnSums_.data();
    for (int x = 0; x < cols; ++x) {
      cs[x] = static_cast<uint16_t>(r0[x] + 2 * r1[x] + r2[x]);
    }
    uint8_t* out = blurred_.ptr<uint8_t>(y);
    out[0] = static_cast<uint8_t>((cs[0] + 2) >> 2);
    out[cols - 1] = static_cast<uint8_t>((cs[cols - 1] + 2) >> 2);
    for (int x = 1; x < cols - 1; ++x) {
      out[x] = static_cast<uint8_t>((cs[x - 1] + 2 * cs[x] + cs[x + 1] + 8) >> 4);
    }
  }

  // Response rows y - 1, y, y + 1 in a ring; the local maxima of row y are taken once row y + 1
  // is computed. Rows and columns within 2 px of the border are never junctions, so every
  // stencil below (3 x 3, averaged over 3 x 3) stays inside the image.
  // Padded to whole blocks, so that every block's maximum is taken over kScanBlock values.
  const int blocks = (cols + kScanBlock - 1) / kScanBlock;
  const auto stride = static_cast<std::size_t>(blocks) * kScanBlock;
  responseRows_.assign(3 * stride, 0);
  blockMax_.assign(static_cast<std::size_t>(blocks), 0);
  junctions_.clear();
  int threshold = static_cast<int>(std::ceil(options_.minResponse * kResponseScale));
  const auto capacity = 2 * static_cast<std::size_t>(options_.maxJunctions);
  int32_t rowMax[3] = {0, 0, 0};
  const auto responseRow = [&](int y) {
    int32_t* out = responseRows_.data() + static_cast<std::size_t>(y % 3) * stride;
    int32_t most = 0;
    const uint8_t* a = blurred_.ptr<uint8_t>(y - 1);
    const uint8_t* b = blurred_.ptr<uint8_t>(y);
    const uint8_t* c = blurred_.ptr<uint8_t>(y + 1);
    for (int x = 1; x < cols - 1; ++x) {
      const int dxx = b[x - 1] + b[x + 1] - 2 * b[x];
      const int dyy = a[x] + c[x] - 2 * b[x];
      const int dxy = a[x - 1] + c[x + 1] - a[x + 1] - c[x - 1];
      out[x] = dxy * dxy - kResponseScale * dxx * dyy;
      most = std::max(most, out[x]);
    }
    rowMax[y % 3] = most;
  };
  responseRow(1);
  responseRow(2);
  for (int y = 2; y < rows - 2; ++y) {
    if ((y % kStopCheckRows) == 0 && stop.reached()) return false;
    responseRow(y + 1);
    const int32_t* up = responseRows_.data() + static_cast<std::size_t>((y - 1) % 3) * stride;
    const int32_t* mid = responseRows_.data() + static_cast<std::size_t>(y % 3) * stride;
    const int32_t* down = responseRows_.data() + static_cast<std::size_t>((y + 1) % 3) * stride;
    if (rowMax[y % 3] < threshold) continue;  // most rows of most frames: nothing to look at
    int32_t* midBlockMax = blockMax_.data();
    for (int n = 0; n < blocks; ++n) {
      const int32_t* block = mid + static_cast<std::size_t>(n) * kScanBlock;
      int32_t m = block[0];
      for (int k = 1; k < kScanBlock; ++k) m = std::max(m, block[k]);
      midBlockMax[n] = m;
    }
    for (int x = 2; x < cols - 2; ++x) {
      if (x % kScanBlock == 0 && midBlockMax[x / kScanBlock] < threshold) {
        x += kScanBlock - 1;  // the whole block is under the threshold
        continue;
      }
      const int32_t r = mid[x];
      if (r < threshold) continue;
      // A strict maximum of its 3 x 3 neighbourhood; ties go to the first in raster order.
      if (!(r >= up[x - 1] && r >= up[x] && r >= up[x + 1] && r >= mid[x - 1] && r > mid[x + 1] &&
            r > down[x - 1] && r > down[x] && r > down[x + 1])) {
        continue;
      }
      Junction j;
      // A parabola through the response either side: the peak to ~0.2 px.
      const double ex = static_cast<double>(mid[x - 1]) - 2.0 * r + mid[x + 1];
      const double ey = static_cast<double>(up[x]) - 2.0 * r + down[x];
      const double dx = ex < 0 ? std::clamp(0.5 * (mid[x - 1] - mid[x + 1]) / ex, -0.5, 0.5) : 0;
      const double dy = ey < 0 ? std::clamp(0.5 * (up[x] - down[x]) / ey, -0.5, 0.5) : 0;
      j.x = static_cast<float>(x + dx);
      j.y = static_cast<float>(y + dy);
      j.response = static_cast<float>(r);
      junctions_.push_back(j);
      if (junctions_.size() == capacity) {
        // Full: keep the stronger half and raise the bar to the weakest kept.
        const auto keep = static_cast<std::ptrdiff_t>(options_.maxJunctions);
        std::nth_element(
            junctions_.begin(), junctions_.begin() + keep, junctions_.end(),
            [](const Junction& p, const Junction& q) { return p.response > q.response; });
        junctions_.resize(static_cast<std::size_t>(keep));
        float weakest = junctions_[0].response;
        for (const Junction& k : junctions_) weakest = std::min(weakest, k.response);
        threshold = std::max(threshold, static_cast<int>(weakest) + 1);
      }
    }
  }
  if (junctions_.size() > static_cast<std::size_t>(options_.maxJunctions)) {
    const auto keep = static_cast<std::ptrdiff_t>(options_.maxJunctions);
    std::nth_element(junctions_.begin(), junctions_.begin() + keep, junctions_.end(),
                     [](const Junction& p, const Junction& q) { return p.response > q.response; });
    junctions_.resize(static_cast<std::size_t>(keep));
  }

  // Only saddles: the Hessian summed over the 3 x 3 neighbourhood has eigenvalues of both signs.
  // (Its eigenvectors bisect the two edges, but on the thin squares of a steep board, where the
  // edges cross at ~25 degrees, blur makes that direction unreliable: the grid search below
  // uses the junctions' positions alone.)
  std::size_t kept = 0;
  for (std::size_t k = 0; k < junctions_.size(); ++k) {
    Junction j = junctions_[k];
    const int x0 = static_cast<int>(std::lround(j.x));
    const int y0 = static_cast<int>(std::lround(j.y));
    if (x0 < 2 || y0 < 2 || x0 > cols - 3 || y0 > rows - 3) continue;
    double hxx = 0, hyy = 0, hxy = 0;
    for (int y = y0 - 1; y <= y0 + 1; ++y) {
      const uint8_t* a = blurred_.ptr<uint8_t>(y - 1);
      const uint8_t* b = blurred_.ptr<uint8_t>(y);
      const uint8_t* c = blurred_.ptr<uint8_t>(y + 1);
      for (int x = x0 - 1; x <= x0 + 1; ++x) {
        hxx += b[x - 1] + b[x + 1] - 2 * b[x];
        hyy += a[x] + c[x] - 2 * b[x];
        hxy += 0.25 * (a[x - 1] + c[x + 1] - a[x + 1] - c[x - 1]);
      }
    }
    if (!(hxx * hyy - hxy * hxy < 0)) continue;  // not a saddle
    j.used = false;
    j.symmetric = pointSymmetric(x0, y0, hxx, hyy, hxy);
    junctions_[kept++] = j;
  }
  junctions_.resize(kept);
  return true;
}

// Whether the image two pixels either way along the Hessian's eigenvectors is light both ways
// along one and dark both ways along the other, by minContrast: so at a checkerboard's inner
// corners (two light and two dark squares, opposite), not at the L-shaped corners of clutter's
// rectangles or the board's outline (one square against the background), which saddle too.
bool CheckerboardDetector::pointSymmetric(int x, int y, double hxx, double hyy, double hxy) const {
  const double mean = 0.5 * (hxx + hyy);
  const double lp = mean + std::sqrt(0.25 * (hxx - hyy) * (hxx - hyy) + hxy * hxy);
  // The eigenvector of the positive eigenvalue points into the light squares.
  double ex = hxy, ey = lp - hxx;
  if (ex * ex + ey * ey < (lp - hyy) * (lp - hyy) + hxy * hxy) {
    ex = lp - hyy;
    ey = hxy;
  }
  const double n = std::hypot(ex, ey);
  if (!(n > 0)) return false;
  constexpr double kRadiusPx = 2.0;
  ex *= kRadiusPx / n;
  ey *= kRadiusPx / n;
  const auto at = [&](double dx, double dy) {
    const int px = std::clamp(static_cast<int>(std::lround(x + dx)), 0, blurred_.cols - 1);
    const int py = std::clamp(static_cast<int>(std::lround(y + dy)), 0, blurred_.rows - 1);
    return static_cast<int>(blurred_.ptr<uint8_t>(py)[px]);
  };
  const int light = std::min(at(ex, ey), at(-ex, -ey));
  const int dark = std::max(at(-ey, ex), at(ey, -ex));
  return light - dark >= options_.minContrast;
}

void CheckerboardDetector::indexJunctions(int cols, int rows) {
  binCols_ = (cols + kBinPx - 1) / kBinPx;
  binRows_ = (rows + kBinPx - 1) / kBinPx;
  binStart_.assign(static_cast<std::size_t>(binCols_) * binRows_ + 1, 0);
  const auto binOf = [&](const Junction& j) {
    const int bx = std::clamp(static_cast<int>(j.x) / kBinPx, 0, binCols_ - 1);
    const int by = std::clamp(static_cast<int>(j.y) / kBinPx, 0, binRows_ - 1);
    return static_cast<std::size_t>(by) * binCols_ + bx;
  };
  for (const Junction& j : junctions_) ++binStart_[binOf(j) + 1];
  for (std::size_t b = 1; b < binStart_.size(); ++b) binStart_[b] += binStart_[b - 1];
  binOrder_.resize(junctions_.size());
  // binStart_[b] is the fill position of bin b while filling; shifted back afterwards.
  for (int k = 0; k < static_cast<int>(junctions_.size()); ++k) {
    binOrder_[static_cast<std::size_t>(
        binStart_[binOf(junctions_[static_cast<std::size_t>(k)])]++)] = k;
  }
  for (std::size_t b = binStart_.size() - 1; b > 0; --b) binStart_[b] = binStart_[b - 1];
  binStart_[0] = 0;
}

// The junction nearest (px, py) within `radius` that is not yet in the grid and has an edge
// along the direction from junction `from` to it. -1 if none.
int CheckerboardDetector::nearest(float px, float py, float radius, int from) const {
  const Junction& f = junctions_[static_cast<std::size_t>(from)];
  const int bx0 = std::max(0, static_cast<int>((px - radius) / kBinPx));
  const int bx1 = std::min(binCols_ - 1, static_cast<int>((px + radius) / kBinPx));
  const int by0 = std::max(0, static_cast<int>((py - radius) / kBinPx));
  const int by1 = std::min(binRows_ - 1, static_cast<int>((py + radius) / kBinPx));
  int best = -1;
  float bestD2 = radius * radius;
  for (int by = by0; by <= by1; ++by) {
    for (int bx = bx0; bx <= bx1; ++bx) {
      const std::size_t b = static_cast<std::size_t>(by) * binCols_ + bx;
      for (int n = binStart_[b]; n < binStart_[b + 1]; ++n) {
        const int k = binOrder_[static_cast<std::size_t>(n)];
        const Junction& j = junctions_[static_cast<std::size_t>(k)];
        const float dx = j.x - px, dy = j.y - py;
        const float d2 = dx * dx + dy * dy;
        if (d2 >= bestD2 || k == from || j.response < kNeighbourResponse * f.response) continue;
        // In the grid already? (queue_ holds the grid's junctions; the grid is small.)
        if (std::find(queue_.begin(), queue_.end(), k) != queue_.end()) continue;
        best = k;
        bestD2 = d2;
      }
    }
  }
  return best;
}

int CheckerboardDetector::quadrantParity(float x, float y, float sx, float sy, float tx,
                                         float ty) const {
  const auto at = [&](float u, float v, int& out) {
    const int px = static_cast<int>(std::lround(x + 0.5f * (u * sx + v * tx)));
    const int py = static_cast<int>(std::lround(y + 0.5f * (u * sy + v * ty)));
    if (px < 0 || py < 0 || px >= blurred_.cols || py >= blurred_.rows) return false;
    out = blurred_.ptr<uint8_t>(py)[px];
    return true;
  };
  int a0, a1, b0, b1;
  if (!at(1, 1, a0) || !at(-1, -1, a1) || !at(1, -1, b0) || !at(-1, 1, b1)) return 0;
  const double contrast = options_.minContrast;
  if (std::min(a0, a1) - std::max(b0, b1) >= contrast) return 1;
  if (std::min(b0, b1) - std::max(a0, a1) >= contrast) return -1;
  return 0;
}

bool CheckerboardDetector::growFrom(int seed, const SearchStop& stop) {
  const Junction& c = junctions_[static_cast<std::size_t>(seed)];
  // The seed's grid steps: of its nearest strong junctions, the pair of vectors, shortest
  // first, whose four squares around the seed alternate light and dark. A pair along one edge
  // and a square's diagonal fails that (its "squares" straddle an edge), and so does a diagonal
  // of a sheared board, shorter there than the steps.
  int near[kSeedNeighbours];
  float nearD2[kSeedNeighbours];
  int nearCount = 0;
  const float r = static_cast<float>(options_.maxStepPx);
  const int bx0 = std::max(0, static_cast<int>((c.x - r) / kBinPx));
  const int bx1 = std::min(binCols_ - 1, static_cast<int>((c.x + r) / kBinPx));
  const int by0 = std::max(0, static_cast<int>((c.y - r) / kBinPx));
  const int by1 = std::min(binRows_ - 1, static_cast<int>((c.y + r) / kBinPx));
  for (int by = by0; by <= by1; ++by) {
    for (int bx = bx0; bx <= bx1; ++bx) {
      const std::size_t b = static_cast<std::size_t>(by) * binCols_ + bx;
      for (int n = binStart_[b]; n < binStart_[b + 1]; ++n) {
        const int k = binOrder_[static_cast<std::size_t>(n)];
        const Junction& j = junctions_[static_cast<std::size_t>(k)];
        if (k == seed || j.response < kNeighbourResponse * c.response) continue;
        const float d2 = (j.x - c.x) * (j.x - c.x) + (j.y - c.y) * (j.y - c.y);
        if (d2 < 4.0f || d2 > r * r) continue;
        // Insertion into the nearest kSeedNeighbours, by distance.
        int at = nearCount < kSeedNeighbours ? nearCount++ : kSeedNeighbours;
        if (at == kSeedNeighbours) {
          if (d2 >= nearD2[kSeedNeighbours - 1]) continue;
          at = kSeedNeighbours - 1;
        }
        while (at > 0 && nearD2[at - 1] > d2) {
          near[at] = near[at - 1];
          nearD2[at] = nearD2[at - 1];
          --at;
        }
        near[at] = k;
        nearD2[at] = d2;
      }
    }
  }
  float step[2][2] = {{0, 0}, {0, 0}};
  int parity0 = 0;
  float bestLength = 0;
  for (int a = 0; a < nearCount; ++a) {
    for (int b = a + 1; b < nearCount; ++b) {
      const Junction& ja = junctions_[static_cast<std::size_t>(near[a])];
      const Junction& jb = junctions_[static_cast<std::size_t>(near[b])];
      const float ax = ja.x - c.x, ay = ja.y - c.y, bx = jb.x - c.x, by = jb.y - c.y;
      const float la = std::sqrt(nearD2[a]), lb = std::sqrt(nearD2[b]);
      const float length = la + lb;
      if (parity0 != 0 && length >= bestLength) continue;
      // Not along one line, and steps of one board: the longer at most 4 times the shorter.
      if (std::abs(ax * by - ay * bx) < 0.25f * la * lb || lb > 4 * la) continue;
      const int parity = quadrantParity(c.x, c.y, ax, ay, bx, by);
      if (parity == 0) continue;
      parity0 = parity;
      bestLength = length;
      step[0][0] = ax, step[0][1] = ay, step[1][0] = bx, step[1][1] = by;
    }
  }
  if (parity0 == 0) return false;
  const int side = 2 * gridHalf_ + 1;
  const auto cell = [&](int i, int j) -> int& {
    return grid_[static_cast<std::size_t>(j + gridHalf_) * side + (i + gridHalf_)];
  };
  const auto inside = [&](int i, int j) {
    return i >= -gridHalf_ && i <= gridHalf_ && j >= -gridHalf_ && j <= gridHalf_;
  };
  const auto filled = [&](int i, int j) { return inside(i, j) && cell(i, j) >= 0; };
  const auto pos = [&](int i, int j) -> const Junction& {
    return junctions_[static_cast<std::size_t>(cell(i, j))];
  };
  std::fill(grid_.begin(), grid_.end(), -1);
  // queue_ holds the grid's cells as junction indices, in the order they were added; the cell
  // of each is recovered from cellOf below.
  queue_.clear();
  struct Cell {
    int i, j;
  };
  Cell cells[64 * 64];
  const int maxCells = std::min(static_cast<int>(sizeof(cells) / sizeof(cells[0])), side * side);
  int head = 0, count = 0;
  cell(0, 0) = seed;
  queue_.push_back(seed);
  cells[count++] = {0, 0};
  imin_ = imax_ = jmin_ = jmax_ = 0;
  const int longest = std::max(nx_, ny_);
  constexpr int kDirs[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  while (head < count) {
    if ((head & 15) == 0 && stop.reached()) break;
    const Cell at = cells[head++];
    const Junction& p = pos(at.i, at.j);
    for (const auto& d : kDirs) {
      const int ni = at.i + d[0], nj = at.j + d[1];
      if (!inside(ni, nj) || cell(ni, nj) >= 0) continue;
      if (std::max(imax_, ni) - std::min(imin_, ni) + 1 > longest + 1 ||
          std::max(jmax_, nj) - std::min(jmin_, nj) + 1 > longest + 1) {
        continue;
      }
      // The step to predict from: the line behind, else the parallel line beside, else the
      // seed's own steps.
      float vx, vy;
      float curveX = 0, curveY = 0;
      if (filled(at.i - d[0], at.j - d[1])) {
        const Junction& b = pos(at.i - d[0], at.j - d[1]);
        vx = p.x - b.x;
        vy = p.y - b.y;
        if (filled(at.i - 2 * d[0], at.j - 2 * d[1])) {
          // Perspective and distortion bend the spacing; on small steps the positions' own
          // noise would dominate the second difference.
          const Junction& bb = pos(at.i - 2 * d[0], at.j - 2 * d[1]);
          if (vx * vx + vy * vy >= 64.0f) {
            curveX = p.x - 2 * b.x + bb.x;
            curveY = p.y - 2 * b.y + bb.y;
          }
        }
      } else {
        bool beside = false;
        for (int s = -1; s <= 1 && !beside; s += 2) {
          const int si = at.i + s * d[1], sj = at.j + s * d[0];
          if (filled(si, sj) && filled(si + d[0], sj + d[1])) {
            const Junction& a = pos(si, sj);
            const Junction& b = pos(si + d[0], sj + d[1]);
            vx = b.x - a.x;
            vy = b.y - a.y;
            beside = true;
          }
        }
        if (!beside) {
          const int e = d[0] != 0 ? 0 : 1;
          const float sign = static_cast<float>(d[0] + d[1]);
          vx = sign * step[e][0];
          vy = sign * step[e][1];
        }
      }
      const float px = p.x + vx + curveX, py = p.y + vy + curveY;
      const float reach = std::max(1.0f, kReach * std::sqrt(vx * vx + vy * vy));
      const int k = nearest(px, py, reach, cell(at.i, at.j));
      if (k < 0) continue;
      const Junction& q = junctions_[static_cast<std::size_t>(k)];
      // The squares around q, with the step just taken and the crossing one measured at p
      // (or the seed's): they must alternate with the parity of q's place in the grid.
      float sx, sy, tx, ty;
      const float gx = (q.x - p.x) * static_cast<float>(d[0] + d[1]);
      const float gy = (q.y - p.y) * static_cast<float>(d[0] + d[1]);
      const int e = d[0] != 0 ? 0 : 1;
      float cx = step[1 - e][0], cy = step[1 - e][1];
      const int oi = e == 0 ? 0 : 1, oj = e == 0 ? 1 : 0;  // the crossing direction
      if (filled(at.i + oi, at.j + oj)) {
        cx = pos(at.i + oi, at.j + oj).x - p.x;
        cy = pos(at.i + oi, at.j + oj).y - p.y;
      } else if (filled(at.i - oi, at.j - oj)) {
        cx = p.x - pos(at.i - oi, at.j - oj).x;
        cy = p.y - pos(at.i - oi, at.j - oj).y;
      }
      if (e == 0) {
        sx = gx, sy = gy, tx = cx, ty = cy;
      } else {
        sx = cx, sy = cy, tx = gx, ty = gy;
      }
      const int want = ((ni + nj) & 1) != 0 ? -parity0 : parity0;
      if (quadrantParity(q.x, q.y, sx, sy, tx, ty) != want) continue;
      // Every parallelogram of grid cells q closes must close in the image too (a board is
      // locally affine): noise saddles on the thin squares of a steep board are near some
      // prediction, but not near all of them.
      bool consistent = true;
      for (const auto& a : kDirs) {
        for (const auto& b : kDirs) {
          if (a[0] * b[0] + a[1] * b[1] != 0 || !consistent) continue;  // perpendicular pairs
          const int ai = ni + a[0], aj = nj + a[1];
          const int bi = ni + b[0], bj = nj + b[1];
          const int ci = ni + a[0] + b[0], cj = nj + a[1] + b[1];
          if (!filled(ai, aj) || !filled(bi, bj) || !filled(ci, cj)) continue;
          const Junction& ja = pos(ai, aj);
          const Junction& jb = pos(bi, bj);
          const Junction& jc = pos(ci, cj);
          const float ex = ja.x + jb.x - jc.x - q.x, ey = ja.y + jb.y - jc.y - q.y;
          const float la = std::hypot(ja.x - jc.x, ja.y - jc.y);
          const float lb = std::hypot(jb.x - jc.x, jb.y - jc.y);
          const float tolerance = std::max(1.0f, kReach * std::min(la, lb));
          consistent = ex * ex + ey * ey <= tolerance * tolerance;
        }
      }
      if (!consistent) continue;
      if (count >= maxCells) break;
      cell(ni, nj) = k;
      queue_.push_back(k);
      cells[count++] = {ni, nj};
      imin_ = std::min(imin_, ni);
      imax_ = std::max(imax_, ni);
      jmin_ = std::min(jmin_, nj);
      jmax_ = std::max(jmax_, nj);
    }
  }
  // Seeds inside an explored lattice grow the same lattice: try none of them again.
  for (int k : queue_) junctions_[static_cast<std::size_t>(k)].used = true;
  if (count < nx_ * ny_) return false;
  // Exactly one full nx x ny rectangle of cells, either way round, is the board.
  int matches = 0;
  int bestI = 0, bestJ = 0;
  bool bestTransposed = false;
  for (int t = 0; t < 2; ++t) {
    const int w = t == 0 ? nx_ : ny_;
    const int h = t == 0 ? ny_ : nx_;
    for (int j0 = jmin_; j0 + h - 1 <= jmax_; ++j0) {
      for (int i0 = imin_; i0 + w - 1 <= imax_; ++i0) {
        bool full = true;
        for (int j = j0; j < j0 + h && full; ++j) {
          for (int i = i0; i < i0 + w && full; ++i) full = cell(i, j) >= 0;
        }
        if (full) {
          ++matches;
          bestI = i0;
          bestJ = j0;
          bestTransposed = t == 1;
        }
      }
    }
  }
  if (matches != 1) return false;
  boardI_ = bestI;
  boardJ_ = bestJ;
  boardTransposed_ = bestTransposed;
  return true;
}

void CheckerboardDetector::extract(std::vector<cv::Point2f>& corners) const {
  const int side = 2 * gridHalf_ + 1;
  const int nx = nx_, ny = ny_;
  const bool transposed = boardTransposed_;
  corners.resize(static_cast<std::size_t>(nx * ny));
  for (int r = 0; r < ny; ++r) {
    for (int c = 0; c < nx; ++c) {
      const int i = transposed ? boardI_ + r : boardI_ + c;
      const int j = transposed ? boardJ_ + c : boardJ_ + r;
      const int k = grid_[static_cast<std::size_t>(j + gridHalf_) * side + (i + gridHalf_)];
      const Junction& q = junctions_[static_cast<std::size_t>(k)];
      corners[static_cast<std::size_t>(r * nx + c)] = cv::Point2f(q.x, q.y);
    }
  }
}

}  // namespace edgetrack
