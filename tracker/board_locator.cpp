// SPDX-License-Identifier: Apache-2.0
// Where in a frame a checkerboard may be: clusters of X-junctions, found in bounded time.
#include "tracker/board_locator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <numeric>

#include "tracker/edge_profile.h"

namespace edgetrack {
namespace {

// The 16 pixels of a Bresenham circle of radius 3, in order around it (FAST's circle).
constexpr int kRing[16][2] = {{0, -3}, {1, -3},  {2, -2},  {3, -1}, {3, 0},  {3, 1},
                              {2, 2},  {1, 3},   {0, 3},   {-1, 3}, {-2, 2}, {-3, 1},
                              {-3, 0}, {-3, -1}, {-2, -2}, {-1, -3}};
constexpr int kRadius = 3;
// Junctions kept for clustering, strongest first: the clustering is quadratic in them.
constexpr std::size_t kMaxJunctions = 1500;
// A junction links to others within this many of its own nearest-neighbour distances: enough
// to reach the next row of a board foreshortened to a third (70 degrees from face-on).
constexpr double kLinkReach = 3.5;

struct Junction {
  int x = 0;
  int y = 0;
  int response = 0;
};

int find(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    parent[static_cast<std::size_t>(i)] =
        parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}

double median(std::vector<double>& v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The mean of the middle half of `v` (reordered): robust like the median, but finer than the
// whole pixels the junctions sit on.
double interquartileMean(std::vector<double>& v) {
  std::sort(v.begin(), v.end());
  const std::size_t lo = v.size() / 4;
  const std::size_t hi = std::max(lo + 1, v.size() - v.size() / 4);
  return std::accumulate(v.begin() + static_cast<std::ptrdiff_t>(lo),
                         v.begin() + static_cast<std::ptrdiff_t>(hi), 0.0) /
         static_cast<double>(hi - lo);
}

// `step` to a fraction of a pixel: the interquartile mean, per component, of every member's
// vector to the junction nearest to itself plus `step` (within a third of a step). Only
// vectors of this one step take part: per-component statistics of each junction's nearest
// neighbour mix the two steps where they are of nearly equal length.
cv::Vec2d refineStep(const std::vector<Junction>& junctions, const std::vector<int>& members,
                     const cv::Vec2d& step, std::vector<double>& xs, std::vector<double>& ys) {
  xs.clear();
  ys.clear();
  const double reach2 = cv::norm(step) * cv::norm(step) / 9;
  for (int i : members) {
    double best = reach2;
    cv::Vec2d found;
    for (int j : members) {
      const cv::Vec2d v(junctions[j].x - junctions[i].x, junctions[j].y - junctions[i].y);
      const double d2 = (v[0] - step[0]) * (v[0] - step[0]) + (v[1] - step[1]) * (v[1] - step[1]);
      if (j != i && d2 < best) {
        best = d2;
        found = v;
      }
    }
    if (best < reach2) {
      xs.push_back(found[0]);
      ys.push_back(found[1]);
    }
  }
  if (xs.size() < 3) return step;
  return {interquartileMean(xs), interquartileMean(ys)};
}

// Mean grey-level difference across the segment from each member junction along `v`, at a
// quarter, half and three quarters of it, `offset` pixels either side. Large along the board's
// grid lines (black one side, white the other), small along a diagonal (inside the squares).
double edgeContrast(const cv::Mat& gray, const std::vector<Junction>& junctions,
                    const std::vector<int>& members, const cv::Vec2d& v, double offset) {
  const double length = cv::norm(v);
  if (length < 1) return 0;
  const cv::Vec2d n = cv::Vec2d(-v[1], v[0]) * (offset / length);
  double sum = 0;
  int count = 0;
  for (int i : members) {
    for (const double t : {0.25, 0.5, 0.75}) {
      const cv::Vec2d q = cv::Vec2d(junctions[i].x, junctions[i].y) + t * v;
      const cv::Vec2d a = q + n;
      const cv::Vec2d b = q - n;
      if (!insideForBilinear(gray, {a[0], a[1]}, 0) || !insideForBilinear(gray, {b[0], b[1]}, 0))
        continue;
      sum += std::abs(bilinear(gray, a[0], a[1]) - bilinear(gray, b[0], b[1]));
      ++count;
    }
  }
  return count > 0 ? sum / count : 0;
}

// The nearest neighbours give two short vectors of the junctions' lattice, but not always the
// board's own steps: a board seen steeply and from the side is sheared so far that a diagonal
// of its squares is the shortest vector (at 70 degrees of pitch near the frame's edge, a
// diagonal of 6 px against steps of 14 and 16). Among the lattice's short vectors, the steps
// are those along which the image has an edge all the way; warping by a diagonal instead
// leaves the squares sheared and the detector fails. Returns them with step1 pointing right
// or down and det([step1 step2]) > 0.
void alignWithEdges(const cv::Mat& gray, const std::vector<Junction>& junctions,
                    const std::vector<int>& members, const cv::Vec2d& b1, const cv::Vec2d& b2,
                    cv::Vec2d& step1, cv::Vec2d& step2) {
  step1 = b1;
  step2 = b2;
  const double area = std::abs(b1[0] * b2[1] - b1[1] * b2[0]);
  if (area < 4) return;  // degenerate: keep what the neighbours said
  struct Candidate {
    int a, b;
    double score;
  };
  std::array<Candidate, 8> candidates{};
  std::size_t count = 0;
  for (int a = 0; a <= 2; ++a) {
    for (int b = -2; b <= 2; ++b) {
      if ((a == 0 && b <= 0) || std::gcd(a, b) != 1) continue;  // one of each +-v, primitive
      const cv::Vec2d v = a * b1 + b * b2;
      // A quarter of the strip's width between parallel grid lines, within what blur allows.
      const double offset = std::clamp(0.25 * area / cv::norm(v), 0.7, 2.0);
      candidates[count++] = {a, b, edgeContrast(gray, junctions, members, v, offset)};
    }
  }
  const auto best =
      std::max_element(candidates.begin(), candidates.begin() + count,
                       [](const Candidate& x, const Candidate& y) { return x.score < y.score; });
  const Candidate* second = nullptr;
  for (std::size_t k = 0; k < count; ++k) {
    const Candidate& c = candidates[k];
    if (std::abs(best->a * c.b - best->b * c.a) != 1) continue;  // with best, a lattice basis
    if (second == nullptr || c.score > second->score) second = &c;
  }
  if (second == nullptr) return;
  cv::Vec2d s1 = best->a * b1 + best->b * b2;
  cv::Vec2d s2 = second->a * b1 + second->b * b2;
  if (s1[0] < 0 || (s1[0] == 0 && s1[1] < 0)) s1 = -s1;
  if (s1[0] * s2[1] - s1[1] * s2[0] < 0) s2 = -s2;
  step1 = s1;
  step2 = s2;
}

}  // namespace

std::vector<BoardRegion> locateBoards(const cv::Mat& gray, int minJunctions, int maxRegions) {
  std::vector<BoardRegion> regions;
  if (gray.type() != CV_8UC1 || gray.cols < 4 * kRadius || gray.rows < 4 * kRadius) {
    return regions;
  }
  // The ChESS response R = SR - DR - 16 |ring mean - local mean|: SR (the sum response) is large
  // where pixels a quarter turn apart differ, DR (the difference response) where opposite ones
  // do (an edge), and the mean term rejects blobs and lines through the centre.
  cv::Mat response(gray.size(), CV_32S, cv::Scalar(0));
  int best = 0;
  for (int y = kRadius; y < gray.rows - kRadius; ++y) {
    const uint8_t* c = gray.ptr<uint8_t>(y);
    int32_t* out = response.ptr<int32_t>(y);
    for (int x = kRadius; x < gray.cols - kRadius; ++x) {
      int v[16];
      int sum = 0;
      for (int k = 0; k < 16; ++k) {
        v[k] = gray.ptr<uint8_t>(y + kRing[k][1])[x + kRing[k][0]];
        sum += v[k];
      }
      int sr = 0;
      for (int k = 0; k < 4; ++k) sr += std::abs((v[k] + v[k + 8]) - (v[k + 4] + v[k + 12]));
      int dr = 0;
      for (int k = 0; k < 8; ++k) dr += std::abs(v[k] - v[k + 8]);
      // Local mean: the centre and its four neighbours, weighted to 16 like the ring's sum.
      const int local =
          c[x] + c[x - 1] + c[x + 1] + gray.ptr<uint8_t>(y - 1)[x] + gray.ptr<uint8_t>(y + 1)[x];
      const int mean = std::abs(sum * 5 - local * 16) / 5;
      const int r = sr - dr - mean;
      out[x] = r;
      best = std::max(best, r);
    }
  }
  // A junction between squares 12 grey levels apart gives SR ~ 8 x 12; keep what reaches a
  // fifth of the frame's best, so a faint clutter X does not hide behind a bright board.
  const int threshold = std::max(96, best / 5);
  std::vector<Junction> junctions;
  for (int y = kRadius + 2; y < gray.rows - kRadius - 2; ++y) {
    const int32_t* row = response.ptr<int32_t>(y);
    for (int x = kRadius + 2; x < gray.cols - kRadius - 2; ++x) {
      const int r = row[x];
      if (r < threshold) continue;
      bool peak = true;  // strict maximum of its 5 x 5 neighbourhood (ties: the first wins)
      for (int dy = -2; dy <= 2 && peak; ++dy) {
        const int32_t* nb = response.ptr<int32_t>(y + dy);
        for (int dx = -2; dx <= 2; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const int o = nb[x + dx];
          if (o > r || (o == r && (dy < 0 || (dy == 0 && dx < 0)))) {
            peak = false;
            break;
          }
        }
      }
      if (peak) junctions.push_back({x, y, r});
    }
  }
  if (junctions.size() < static_cast<std::size_t>(std::max(minJunctions, 2))) return regions;
  if (junctions.size() > kMaxJunctions) {
    std::nth_element(junctions.begin(), junctions.begin() + kMaxJunctions, junctions.end(),
                     [](const Junction& a, const Junction& b) { return a.response > b.response; });
    junctions.resize(kMaxJunctions);
  }

  const int n = static_cast<int>(junctions.size());
  std::vector<double> nearest(static_cast<std::size_t>(n), 1e18);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double dx = junctions[i].x - junctions[j].x;
      const double dy = junctions[i].y - junctions[j].y;
      const double d2 = dx * dx + dy * dy;
      nearest[i] = std::min(nearest[i], d2);
      nearest[j] = std::min(nearest[j], d2);
    }
  }
  for (double& d : nearest) d = std::sqrt(d);
  std::vector<int> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double reach = kLinkReach * std::min(nearest[i], nearest[j]);
      const double dx = junctions[i].x - junctions[j].x;
      const double dy = junctions[i].y - junctions[j].y;
      if (dx * dx + dy * dy > reach * reach) continue;
      const int a = find(parent, i);
      const int b = find(parent, j);
      if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
  }
  std::vector<int> size(static_cast<std::size_t>(n), 0);
  for (int i = 0; i < n; ++i) ++size[static_cast<std::size_t>(find(parent, i))];
  std::vector<int> roots;
  for (int i = 0; i < n; ++i) {
    if (parent[static_cast<std::size_t>(i)] == i &&
        size[static_cast<std::size_t>(i)] >= minJunctions)
      roots.push_back(i);
  }
  std::sort(roots.begin(), roots.end(), [&](int a, int b) {
    return size[static_cast<std::size_t>(a)] > size[static_cast<std::size_t>(b)];
  });
  if (static_cast<int>(roots.size()) > maxRegions)
    roots.resize(static_cast<std::size_t>(maxRegions));
  std::vector<double> spacing;
  std::vector<int> members;
  std::vector<double> c[4];  // step1 x, y and step2 x, y of every member
  for (int root : roots) {
    int x0 = gray.cols, y0 = gray.rows, x1 = 0, y1 = 0;
    spacing.clear();
    members.clear();
    for (int i = 0; i < n; ++i) {
      if (find(parent, i) != root) continue;
      members.push_back(i);
      x0 = std::min(x0, junctions[i].x);
      y0 = std::min(y0, junctions[i].y);
      x1 = std::max(x1, junctions[i].x);
      y1 = std::max(y1, junctions[i].y);
      spacing.push_back(nearest[i]);
    }
    std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
    BoardRegion r;
    r.spacingPx = spacing[spacing.size() / 2];
    r.junctions = size[static_cast<std::size_t>(root)];
    // The two grid steps: per member its nearest neighbour, then its nearest one at least 30
    // degrees off that line; signs made consistent (step1 points right or down, the pair turns
    // positively), medians per component.
    for (auto& v : c) v.clear();
    for (int i : members) {
      double best1 = 1e18, best2 = 1e18;
      double v1x = 0, v1y = 0, v2x = 0, v2y = 0;
      for (int j : members) {
        if (j == i) continue;
        const double dx = junctions[j].x - junctions[i].x;
        const double dy = junctions[j].y - junctions[i].y;
        const double d2 = dx * dx + dy * dy;
        if (d2 < best1) {
          best1 = d2;
          v1x = dx;
          v1y = dy;
        }
      }
      if (v1x < 0 || (v1x == 0 && v1y < 0)) {
        v1x = -v1x;
        v1y = -v1y;
      }
      for (int j : members) {
        if (j == i) continue;
        const double dx = junctions[j].x - junctions[i].x;
        const double dy = junctions[j].y - junctions[i].y;
        const double d2 = dx * dx + dy * dy;
        const double cross = v1x * dy - v1y * dx;  // |sin| >= 0.5: 30 degrees or more off
        if (d2 < best2 && cross * cross >= 0.25 * d2 * best1) {
          best2 = d2;
          v2x = cross > 0 ? dx : -dx;
          v2y = cross > 0 ? dy : -dy;
        }
      }
      if (best2 == 1e18) continue;
      c[0].push_back(v1x);
      c[1].push_back(v1y);
      c[2].push_back(v2x);
      c[3].push_back(v2y);
    }
    double m[4] = {r.spacingPx, 0, 0, r.spacingPx};
    if (!c[0].empty()) {
      for (int k = 0; k < 4; ++k) m[k] = median(c[k]);
    }
    alignWithEdges(gray, junctions, members, cv::Vec2d(m[0], m[1]), cv::Vec2d(m[2], m[3]), r.step1,
                   r.step2);
    r.step1 = refineStep(junctions, members, r.step1, c[0], c[1]);
    r.step2 = refineStep(junctions, members, r.step2, c[2], c[3]);
    // The outer row of squares and a margin for the detector: two of the longer step each way
    // (a foreshortened board's outer squares are long along one side), at least 8 px.
    const double longer = std::max({r.spacingPx, cv::norm(r.step1), cv::norm(r.step2)});
    const int margin = static_cast<int>(std::ceil(std::max(8.0, 2.0 * longer)));
    r.roi = cv::Rect(
        cv::Point(std::max(0, x0 - margin), std::max(0, y0 - margin)),
        cv::Point(std::min(gray.cols, x1 + margin + 1), std::min(gray.rows, y1 + margin + 1)));
    regions.push_back(r);
  }
  return regions;
}

}  // namespace edgetrack
