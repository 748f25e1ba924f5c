// SPDX-License-Identifier: Apache-2.0
// Finds one checkerboard in a gray image and estimates its pose by IPPE and LM refinement.
#include "tracker/checkerboard_tracker.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <numbers>
#include <thread>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "tracker/board_locator.h"
#include "tracker/distortion.h"

namespace edgetrack {
namespace {

double rmsError(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
  double sum = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double dx = a[k].x - b[k].x;
    const double dy = a[k].y - b[k].y;
    sum += dx * dx + dy * dy;
  }
  return a.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(a.size()));
}

// Mean grey of the interior squares that are light when `corners` (row-major, nx per row) are in
// canonical order, minus that of the ones that are dark: the square between corners (a, b) and
// (a+1, b+1) is canonical square (a+1, b+1), dark when a + b is even. Positive for a canonical
// ordering, negative for its 180-degree reversal.
double squareContrastOf(const cv::Mat& gray, const std::vector<cv::Point2f>& corners, int nx,
                        int ny) {
  double sum[2] = {0, 0};
  int count[2] = {0, 0};
  constexpr float kSamples[3] = {0.3f, 0.5f, 0.7f};
  for (int b = 0; b + 1 < ny; ++b) {
    for (int a = 0; a + 1 < nx; ++a) {
      const cv::Point2f& p00 = corners[static_cast<std::size_t>(b * nx + a)];
      const cv::Point2f& p10 = corners[static_cast<std::size_t>(b * nx + a + 1)];
      const cv::Point2f& p01 = corners[static_cast<std::size_t>((b + 1) * nx + a)];
      const cv::Point2f& p11 = corners[static_cast<std::size_t>((b + 1) * nx + a + 1)];
      for (float v : kSamples) {
        for (float u : kSamples) {
          // Bilinear inside the quad: close enough to the homography at the square's centre.
          const cv::Point2f p =
              (1 - u) * (1 - v) * p00 + u * (1 - v) * p10 + (1 - u) * v * p01 + u * v * p11;
          const int x = static_cast<int>(std::lround(p.x));
          const int y = static_cast<int>(std::lround(p.y));
          if (x < 0 || y < 0 || x >= gray.cols || y >= gray.rows) continue;
          const int parity = (a + b) & 1;
          sum[parity] += gray.at<uint8_t>(y, x);
          ++count[parity];
        }
      }
    }
  }
  if (count[0] == 0 || count[1] == 0) return 0;
  return sum[1] / count[1] - sum[0] / count[0];
}

bool canonicaliseCorners(const cv::Mat& gray, const BoardSpec& board, double minColourContrast,
                         const std::vector<cv::Point2f>& corners,
                         std::vector<cv::Point2f>& canonical) {
  const int nx = board.innerCornersX;
  const int ny = board.innerCornersY;
  const auto at = [&](int i, int j) -> const cv::Point2f& {
    return corners[static_cast<std::size_t>(j * nx + i)];
  };

  // The printed face is seen un-mirrored, so the board's x step cross y step is positive in image
  // coordinates (y down). Identity and reversal keep the detected handedness, the two flips
  // invert it: this keeps one of the two pairs.
  const cv::Point2f xv = at(nx - 1, 0) - at(0, 0);
  const cv::Point2f yv = at(0, ny - 1) - at(0, 0);
  const double cross = static_cast<double>(xv.x) * yv.y - static_cast<double>(xv.y) * yv.x;
  if (!(std::abs(cross) > 1.0)) return false;
  const bool keepHandedness = cross > 0;

  // Colour decides within the pair; every interior square votes (squareContrastOf). Reversal
  // (and, since nx + ny is odd, exactly one of the flips) inverts the parity.
  const double contrast = squareContrastOf(gray, corners, nx, ny);
  if (!(std::abs(contrast) >= minColourContrast)) return false;
  const int wantParity = contrast > 0 ? 0 : 1;

  // Parity offset of each ordering: how it shifts (a + b) of the interior squares.
  bool flipI = false;
  bool flipJ = false;
  if (keepHandedness) {
    const bool reverse = wantParity == 1;  // identity has offset 0, reversal offset 1
    flipI = flipJ = reverse;
  } else if ((nx & 1) == wantParity) {
    flipI = true;  // flip columns: offset nx
  } else {
    flipJ = true;  // flip rows: offset ny
  }
  canonical.resize(corners.size());
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int si = flipI ? nx - 1 - i : i;
      const int sj = flipJ ? ny - 1 - j : j;
      canonical[static_cast<std::size_t>(j * nx + i)] = at(si, sj);
    }
  }
  return true;
}

// Looks for the board in the regions locateBoards() finds, each warped so that its squares are
// ~12 px and square: by an affine that takes the cluster's two grid steps to the image axes
// (undoing foreshortening), else by a plain scale. findChessboardCornersSB first (it copes with
// noise), then findChessboardCorners on the same small image. Bounded: the regions are small.
bool findInRegions(const cv::Mat& gray, const BoardSpec& board, std::vector<cv::Point2f>& corners) {
  const int nx = board.innerCornersX;
  const int ny = board.innerCornersY;
  constexpr double kStepPx = 12;
  constexpr int kMaxRegions = 3;
  constexpr int kMaxWarpedPixels = 1 << 20;
  const int minJunctions = (nx * ny * 3 + 4) / 5;  // 60 %: blur or glare may hide a few
  const cv::Size pattern(nx, ny);
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
  cv::Mat warped;
  for (const BoardRegion& r : locateBoards(gray, minJunctions, kMaxRegions)) {
    const cv::Matx22d steps(r.step1[0], r.step2[0], r.step1[1], r.step2[1]);
    const double scale = std::clamp(kStepPx / r.spacingPx, 1.0, 4.0);
    cv::Matx22d warps[2] = {cv::Matx22d::eye() * scale, cv::Matx22d::eye() * scale};
    int count = 1;
    if (cv::determinant(steps) > 4.0) {
      warps[0] = steps.inv() * kStepPx;  // step1 -> (12, 0), step2 -> (0, 12)
      count = 2;
    }
    for (int w = 0; w < count; ++w) {
      const cv::Matx22d& m = warps[w];
      double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
      for (int k = 0; k < 4; ++k) {
        const cv::Vec2d p = m * cv::Vec2d((k & 1) != 0 ? r.roi.x + r.roi.width : r.roi.x,
                                          (k & 2) != 0 ? r.roi.y + r.roi.height : r.roi.y);
        x0 = std::min(x0, p[0]);
        x1 = std::max(x1, p[0]);
        y0 = std::min(y0, p[1]);
        y1 = std::max(y1, p[1]);
      }
      const cv::Size size(static_cast<int>(std::ceil(x1 - x0)),
                          static_cast<int>(std::ceil(y1 - y0)));
      if (size.width < 16 || size.height < 16 || size.area() > kMaxWarpedPixels) continue;
      const cv::Matx23d affine(m(0, 0), m(0, 1), -x0, m(1, 0), m(1, 1), -y0);
      // warpAffine keeps pixel centres at integers in both images: no half-pixel shift.
      cv::warpAffine(gray, warped, affine, size, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
      corners.clear();
      if (!cv::findChessboardCornersSB(warped, pattern, corners, 0) &&
          !cv::findChessboardCorners(warped, pattern, corners, flags)) {
        continue;
      }
      if (corners.size() != static_cast<std::size_t>(nx * ny)) continue;
      const cv::Matx22d back = m.inv();
      for (cv::Point2f& c : corners) {
        const cv::Vec2d p = back * cv::Vec2d(c.x + x0, c.y + y0);
        c = cv::Point2f(static_cast<float>(p[0]), static_cast<float>(p[1]));
      }
      return true;
    }
  }
  corners.clear();
  return false;
}

// OpenCV's detector (CheckerboardOptions::detector kOpenCv): the corners in its own order.
bool findWithOpenCv(const cv::Mat& gray, const BoardSpec& board, const CheckerboardOptions& options,
                    std::vector<cv::Point2f>& corners) {
  const int nx = board.innerCornersX;
  const int ny = board.innerCornersY;
  // FAST_CHECK rejects frames without a board in a few ms instead of ~150 ms.
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE |
                    (options.fastCheck ? cv::CALIB_CB_FAST_CHECK : 0);
  corners.clear();
  // Without the fast check, the bounded look first: OpenCV's search of the whole frame runs
  // for seconds on noisy frames, the regions' for tens of milliseconds.
  const bool inRegion = !options.fastCheck && findInRegions(gray, board, corners);
  if (!inRegion && !cv::findChessboardCorners(gray, cv::Size(nx, ny), corners, flags)) {
    // Without the fast check, a second look at twice the size: OpenCV's quads need squares of
    // ~6 px, and at 1 m the 5 mm board's are 4.7 px (found at 15 of 36 places, against 36 of 36
    // upscaled, in less time than the failed first look took). Only the coarse corners come
    // from it; cornerSubPix and the grid refiner work on the frame itself.
    corners.clear();
    if (options.fastCheck) return false;
    cv::Mat twice;
    cv::resize(gray, twice, cv::Size(), 2.0, 2.0, cv::INTER_LINEAR);
    if (!cv::findChessboardCorners(twice, cv::Size(nx, ny), corners, flags)) return false;
    // Pixel centres sit at integers in both images: x = (X + 0.5) / 2 - 0.5.
    for (cv::Point2f& c : corners)
      c = (c + cv::Point2f(0.5f, 0.5f)) * 0.5f - cv::Point2f(0.5f, 0.5f);
  }
  return true;
}

// cornerSubPix on every corner. The window must stay inside the four squares around each
// corner, so it scales with the smallest spacing the board shows (foreshortened or far boards
// have small squares). False when the corners are too close for any window.
bool subPixel(const cv::Mat& gray, const BoardSpec& board, const CheckerboardOptions& options,
              std::vector<cv::Point2f>& corners) {
  const double minSpacing = gridLineSpacing(corners, board.innerCornersX, board.innerCornersY);
  if (!std::isfinite(minSpacing) || minSpacing < 2) return false;
  const int half =
      std::clamp(static_cast<int>(std::lround(options.subPixWindowFraction * minSpacing)),
                 options.minSubPixHalfWindow, options.maxSubPixHalfWindow);
  cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
  return true;
}

// The full search: the detector, then the board frame's canonical order; OpenCV's corners get
// cornerSubPix first (ours are refined by the caller, see refineFound). Free of the tracker's
// state, so the asynchronous search can run it with its own detector and copies.
bool findCanonicalCorners(const cv::Mat& gray, const BoardSpec& board,
                          const CheckerboardOptions& options, CheckerboardDetector& detector,
                          const SearchStop& stop, std::vector<cv::Point2f>& corners,
                          std::vector<cv::Point2f>& canonical) {
  if (options.detector == BoardDetector::kSaddle) {
    if (detector.detect(gray, corners, stop) != DetectStatus::kFound) return false;
  } else if (!findWithOpenCv(gray, board, options, corners) ||
             corners.size() != static_cast<std::size_t>(board.cornerCount()) ||
             !subPixel(gray, board, options, corners)) {
    return false;
  }
  return canonicaliseCorners(gray, board, options.minColourContrast, corners, canonical);
}

}  // namespace

// The asynchronous full search's shared state. The worker thread owns a reference, so a tracker
// destroyed while OpenCV is still searching (it cannot be interrupted) leaves nothing dangling.
struct CheckerboardTracker::Search {
  enum State { kIdle, kQueued, kRunning, kDone };
  BoardSpec board;
  CheckerboardOptions options;
  std::mutex mutex;
  std::condition_variable wake;
  State state = kIdle;
  bool quit = false;
  // Touched by the worker only while kQueued/kRunning, by the tracker only while kIdle/kDone.
  cv::Mat image;
  std::vector<cv::Point2f> corners;
  std::vector<cv::Point2f> canonical;
  bool found = false;
  // Where our detector stops: no search keeps a core busy long after its frame.
  std::chrono::steady_clock::time_point deadline;
  std::atomic<bool> stop{false};
  std::unique_ptr<CheckerboardDetector> detector;

  static void run(std::shared_ptr<Search> self) {
    std::unique_lock lock(self->mutex);
    for (;;) {
      self->wake.wait(lock, [&] { return self->quit || self->state == kQueued; });
      if (self->quit) return;
      self->state = kRunning;
      lock.unlock();
      bool ok = false;
      try {
        ok = findCanonicalCorners(self->image, self->board, self->options, *self->detector,
                                  SearchStop{self->deadline, &self->stop}, self->corners,
                                  self->canonical);
      } catch (const std::exception&) {
        ok = false;  // a pathological image: not found
      }
      lock.lock();
      self->found = ok;
      self->state = kDone;
      self->wake.notify_all();
    }
  }
};

CheckerboardTracker::~CheckerboardTracker() {
  if (!search_) return;
  bool running;
  {
    std::unique_lock lock(search_->mutex);
    search_->quit = true;
    search_->stop = true;
    search_->wake.notify_all();
    // An ordinary search ends within milliseconds: wait for it, so that the process does not exit
    // with OpenCV still running on another thread.
    search_->wake.wait_for(lock, std::chrono::seconds(2),
                           [&] { return search_->state != Search::kRunning; });
    running = search_->state == Search::kRunning;
  }
  // Joining a search stuck in OpenCV could hold up shutdown for minutes: let it finish alone.
  if (running) {
    thread_.detach();
  } else {
    thread_.join();
  }
}

bool CheckerboardTracker::searchPending() const {
  if (!search_) return false;
  std::lock_guard lock(search_->mutex);
  return search_->state == Search::kQueued || search_->state == Search::kRunning;
}

std::string CheckerboardOptions::validate() const {
  if (!(maxReprojectionErrorPx > 0) || !std::isfinite(maxReprojectionErrorPx))
    return fmt::format("maxReprojectionErrorPx must be > 0, got {}", maxReprojectionErrorPx);
  if (!(ambiguityRatio > 0 && ambiguityRatio <= 1))
    return fmt::format("ambiguityRatio must be in (0, 1], got {}", ambiguityRatio);
  if (!(searchBudgetMs >= 0) || !std::isfinite(searchBudgetMs))
    return fmt::format("searchBudgetMs must be >= 0, got {}", searchBudgetMs);
  if (!(ambiguityMinAngleDeg >= 0))
    return fmt::format("ambiguityMinAngleDeg must be >= 0, got {}", ambiguityMinAngleDeg);
  if (!(minColourContrast > 0) || !std::isfinite(minColourContrast))
    return fmt::format("minColourContrast must be > 0 grey levels, got {}", minColourContrast);
  if (!(subPixWindowFraction > 0 && subPixWindowFraction < 1))
    return fmt::format("subPixWindowFraction must be in (0, 1), got {}", subPixWindowFraction);
  if (!(centredProfilesBelowPx >= 0))
    return fmt::format("centredProfilesBelowPx must be >= 0, got {}", centredProfilesBelowPx);
  if (minSubPixHalfWindow < 1 || maxSubPixHalfWindow < minSubPixHalfWindow)
    return fmt::format("sub-pixel half window range {}..{} must satisfy 1 <= min <= max",
                       minSubPixHalfWindow, maxSubPixHalfWindow);
  return {};
}

std::unique_ptr<CheckerboardTracker> CheckerboardTracker::create(uint16_t id,
                                                                 const BoardSpec& board,
                                                                 const CheckerboardOptions& options,
                                                                 std::string* error) {
  std::string e = board.validate();
  if (!e.empty()) e = "board: " + e;
  if (e.empty()) {
    e = options.validate();
    if (!e.empty()) e = "checkerboard options: " + e;
  }
  if (!e.empty()) {
    if (error != nullptr) *error = fmt::format("checkerboard target {}: {}", id, e);
    return nullptr;
  }
  return std::unique_ptr<CheckerboardTracker>(new CheckerboardTracker(id, board, options));
}

CheckerboardTracker::CheckerboardTracker(uint16_t id, const BoardSpec& board,
                                         const CheckerboardOptions& options)
    : id_(id),
      board_(board),
      options_(options),
      objectPoints_(board.objectPoints()),
      refiner_(board.innerCornersX, board.innerCornersY,
               GridRefinerOptions{.centredBelowPx = options.centredProfilesBelowPx}),
      detector_(board.innerCornersX, board.innerCornersY) {
  const auto n = static_cast<std::size_t>(board.cornerCount());
  for (const cv::Point3f& p : objectPoints_) {
    targetPoints_.emplace_back(p.x, p.y, p.z);
    turnedObjectPoints_.emplace_back(-p.y, p.x, p.z);  // Rz(90) p
  }
  normalised_.resize(n);
  if (options_.searchBudgetMs > 0) {
    search_ = std::make_shared<Search>();
    search_->board = board_;
    search_->options = options_;
    search_->detector =
        std::make_unique<CheckerboardDetector>(board.innerCornersX, board.innerCornersY);
    search_->corners.reserve(n);
    search_->canonical.reserve(n);
    thread_ = std::thread(&Search::run, search_);
  }
  corners_.reserve(n);
  canonical_.resize(n);
  projected_.resize(n);
}

void CheckerboardTracker::process(const cv::Mat& gray, const CameraModel& camera,
                                  TargetObservation& out) {
  const auto start = std::chrono::steady_clock::now();
  out = TargetObservation{};
  out.targetId = id_;
  out.kind = TargetKind::kCheckerboard;
  try {
    bool found = false;
    if (!history_.empty() && options_.trackingMode) {
      found = track(gray, camera, out);
      if (found) {
        out.flags |= obsflags::kTracked;
      } else {
        out = TargetObservation{};  // a failed track leaves no trace; the full search decides
        out.targetId = id_;
        out.kind = TargetKind::kCheckerboard;
      }
    }
    if (!found) {
      found = search_ ? searchBounded(gray, camera,
                                      start + std::chrono::microseconds(static_cast<int64_t>(
                                                  options_.searchBudgetMs * 1000)),
                                      out)
                      : detect(gray, camera, out);
    }
    out.found = found;
  } catch (const std::exception&) {
    // cv::Exception (or bad_alloc) from OpenCV on a pathological image: report not found.
    out.found = false;
  }
  if (out.found) {
    history_.add(out.pose);
  } else {
    history_.clear();
    out.flags &= ~obsflags::kFound;
    out.pose = Pose{};
    out.covarianceValid = false;
  }
  out.processingUs =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
}

bool CheckerboardTracker::track(const cv::Mat& gray, const CameraModel& camera,
                                TargetObservation& out) {
  if (gray.empty() || gray.type() != CV_8UC1 || gray.cols != camera.width ||
      gray.rows != camera.height) {
    return false;
  }
  const Pose predicted = history_.predict();
  const Eigen::Isometry3d t = predicted.isometry();
  for (std::size_t n = 0; n < targetPoints_.size(); ++n) {
    const Eigen::Vector3d c = t * targetPoints_[n];
    if (!(c.z() > 0)) return false;
    const Eigen::Vector2d px = distortToPixel(camera, c.head<2>() / c.z());
    // The corner and its search band must be inside the image, or the full search takes over.
    constexpr double kBorderPx = 8;
    if (!(px.x() >= kBorderPx && px.y() >= kBorderPx && px.x() < gray.cols - kBorderPx &&
          px.y() < gray.rows - kBorderPx)) {
      return false;
    }
    canonical_[n] = cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y()));
  }
  const double minSpacing = gridLineSpacing(canonical_, board_.innerCornersX, board_.innerCornersY);
  // Local refinement around the prediction: whole grid lines, searched up to 0.45 of a square
  // either side, so a board that moved less than that since the last frame is kept.
  if (!refiner_.refine(gray, camera, canonical_, nullptr, 0.45 * minSpacing)) return false;
  out.flags |= obsflags::kGridRefined;
  // Still this board, the right way round: its dark squares must be the dark ones.
  if (!(squareContrast(gray, canonical_) >= options_.minColourContrast)) return false;
  return solve(camera, &predicted, out);
}

bool CheckerboardTracker::detect(const cv::Mat& gray, const CameraModel& camera,
                                 TargetObservation& out) {
  if (!frameFits(gray, camera, out)) return false;
  if (!findCanonicalCorners(gray, board_, options_, detector_, SearchStop{}, corners_,
                            canonical_)) {
    return false;
  }
  refineFound(gray, camera, out);
  return solve(camera, nullptr, out);
}

void CheckerboardTracker::refineFound(const cv::Mat& gray, const CameraModel& camera,
                                      TargetObservation& out) {
  if (options_.detector == BoardDetector::kSaddle) {
    // Our detector's corners are within ~1 px: the grid refiner takes them as tracking mode
    // takes a prediction. cornerSubPix only where the lines cannot be fitted from there: its
    // window, on the thin squares of a steep board, is pulled by the next grid line.
    const double spacing = gridLineSpacing(canonical_, board_.innerCornersX, board_.innerCornersY);
    if (options_.gridRefinement &&
        refiner_.refine(gray, camera, canonical_, nullptr, 0.45 * spacing)) {
      out.flags |= obsflags::kGridRefined;
      return;
    }
    if (!subPixel(gray, board_, options_, canonical_)) return;
  }
  // cornerSubPix leaves ~0.05 px per corner; fitting whole grid lines takes that to ~0.001 px on
  // clean frames. When the lines cannot be fitted the cornerSubPix corners stand.
  if (options_.gridRefinement && refiner_.refine(gray, camera, canonical_)) {
    out.flags |= obsflags::kGridRefined;
  }
}

bool CheckerboardTracker::frameFits(const cv::Mat& gray, const CameraModel& camera,
                                    TargetObservation& out) const {
  if (gray.empty() || gray.type() != CV_8UC1) return false;
  if (gray.cols != camera.width || gray.rows != camera.height) {
    out.flags |= obsflags::kCalibrationMismatch;
    return false;
  }
  return true;
}

bool CheckerboardTracker::searchBounded(const cv::Mat& gray, const CameraModel& camera,
                                        std::chrono::steady_clock::time_point deadline,
                                        TargetObservation& out) {
  if (!frameFits(gray, camera, out)) return false;
  Search& search = *search_;
  std::unique_lock lock(search.mutex);
  bool sameFrame = false;
  if (search.state == Search::kIdle) {
    gray.copyTo(search.image);  // allocates on the first search only: same size every time
    // A search that overruns this frame's budget runs on beside the pipeline for at most one
    // more budget (its result then seeds the next frame) and is stopped there.
    search.deadline =
        deadline + std::chrono::microseconds(static_cast<int64_t>(options_.searchBudgetMs * 1000));
    search.state = Search::kQueued;
    search.wake.notify_all();
    search.wake.wait_until(lock, deadline, [&] { return search.state == Search::kDone; });
    sameFrame = true;
  }
  if (search.state != Search::kDone) {
    // Still running past its budget: this frame gets no pose, the next ones keep their budget.
    out.flags |= obsflags::kSearchPending;
    return false;
  }
  const bool found = search.found;
  if (found) std::copy(search.canonical.begin(), search.canonical.end(), canonical_.begin());
  search.state = Search::kIdle;
  lock.unlock();
  if (!found) return false;
  if (sameFrame) {
    refineFound(gray, camera, out);
  } else {
    // The corners are from an older frame: use them as tracking mode uses a prediction.
    const double minSpacing =
        gridLineSpacing(canonical_, board_.innerCornersX, board_.innerCornersY);
    if (!refiner_.refine(gray, camera, canonical_, nullptr, 0.45 * minSpacing)) return false;
    if (!(squareContrast(gray, canonical_) >= options_.minColourContrast)) return false;
    out.flags |= obsflags::kGridRefined;
  }
  return solve(camera, nullptr, out);
}

bool CheckerboardTracker::solve(const CameraModel& camera, const Pose* warmStart,
                                TargetObservation& out) {
  // Our own refinement rather than solvePnPRefineLM: that one works on the rotation vector and
  // stalls near 180 degrees of rotation (a board rolled upside down), leaving ~1 px of error.
  for (std::size_t n = 0; n < canonical_.size(); ++n) {
    normalised_[n] = undistortFromPixel(camera, {canonical_[n].x, canonical_[n].y});
  }
  Pose candidates[4];
  int used = 0;
  if (warmStart != nullptr) {
    candidates[used++] = *warmStart;
  } else {
    // IPPE returns both planar solutions; the wrong one can win by a hair on a facing or far
    // board, so refine each and keep the better.
    const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
    const cv::Matx<double, 5, 1> dist(camera.distortion[0], camera.distortion[1],
                                      camera.distortion[2], camera.distortion[3],
                                      camera.distortion[4]);
    used = solveIppe(k, dist, candidates);
    if (used <= 0) return false;
  }
  PoseSolverResult results[4];
  double errors[4];
  int best = -1;
  for (int s = 0; s < used; ++s) {
    errors[s] = std::numeric_limits<double>::infinity();
    if (!refinePose(targetPoints_.data(), normalised_.data(), targetPoints_.size(), camera.fx,
                    camera.fy, candidates[s], &results[s])) {
      continue;
    }
    errors[s] = results[s].rmsPx;
    if (best < 0 || errors[s] < errors[best]) best = s;
  }
  if (best < 0 || !std::isfinite(errors[best])) return false;
  // The other planar solution: the best-fitting refined candidate that is a clearly different
  // pose. Candidates that refined into the chosen pose (the two IPPE solves give each solution
  // twice; a weak alternative can slide into the better minimum) are no alternative, so a board
  // whose second solution does not survive refinement reports 0, as tracking mode does.
  int alternative = -1;
  for (int s = 0; s < used; ++s) {
    if (s == best || !std::isfinite(errors[s])) continue;
    const double angleDeg =
        rotationAngleBetween(candidates[s].orientation, candidates[best].orientation) * 180.0 /
        std::numbers::pi;
    if (angleDeg <= options_.ambiguityMinAngleDeg) continue;
    if (alternative < 0 || errors[s] < errors[alternative]) alternative = s;
  }
  if (alternative >= 0 && errors[alternative] > 0) {
    out.ambiguity = std::clamp(errors[best] / errors[alternative], 0.0, 1.0);
    // Ambiguous: another, clearly different pose explains the corners almost as well.
    if (out.ambiguity > options_.ambiguityRatio) out.flags |= obsflags::kAmbiguous;
  }
  const Pose& pose = candidates[best];
  if (!pose.positionM.allFinite() || !pose.orientation.coeffs().allFinite()) return false;
  const Eigen::Matrix3d rot = pose.orientation.toRotationMatrix();
  if (std::abs(rot.determinant() - 1.0) > 1e-6) return false;

  // The reported error is measured in the image itself, through the distortion. Every corner,
  // not only the origin, must lie in front of the camera.
  for (std::size_t n = 0; n < targetPoints_.size(); ++n) {
    const Eigen::Vector3d c = rot * targetPoints_[n] + pose.positionM;
    if (!(c.z() > 0)) return false;
    const Eigen::Vector2d px = distortToPixel(camera, c.head<2>() / c.z());
    projected_[n] = cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y()));
  }
  out.reprojectionErrorPx = rmsError(projected_, canonical_);
  out.cornerCount = static_cast<uint16_t>(canonical_.size());
  if (!std::isfinite(out.reprojectionErrorPx)) return false;
  if (results[best].converged) out.flags |= obsflags::kRefined;
  if (out.reprojectionErrorPx > options_.maxReprojectionErrorPx) {
    out.flags |= obsflags::kHighReprojection;
    return false;
  }
  out.pose = pose;
  out.covarianceValid = results[best].covarianceValid;
  out.covariance = results[best].covariance;
  if ((out.flags & obsflags::kGridRefined) != 0) {
    // Grid-refined corners are intersections of fitted lines, so their errors are not 2 N
    // independent numbers but 2 per line (offset and angle) of nx + ny lines. The solver's
    // covariance scales the residual variance by 1 / (2 N - 6) degrees of freedom; the errors
    // have 2 (nx + ny) - 6 of them, so the pose moves ~(2 N - 6) / (2 (nx + ny) - 6) times
    // more, in variance, than it says (4.25 on a 9 x 6 board; the test bed measured ~4.5, see
    // docs/ACCURACY.md, "The published covariance").
    const double corners = static_cast<double>(targetPoints_.size());
    const double lines = board_.innerCornersX + board_.innerCornersY;
    if (2 * lines > 6) {
      const double inflate = (2 * corners - 6) / (2 * lines - 6);
      for (double& v : out.covariance) v *= inflate;
    }
  }
  out.flags |= obsflags::kFound;
  return true;
}

int CheckerboardTracker::solveIppe(const cv::Matx33d& k, const cv::Matx<double, 5, 1>& dist,
                                   Pose out[4]) {
  // OpenCV 4.6's IPPE converts its rotations to rotation vectors, which is singular at 180
  // degrees: for a board rolled upside down it returns garbage (|r| ~ 1e6), or near it a rotation
  // that is merely wrong, which refinement cannot always repair (seen: 34 degrees off with 0.87 px
  // of error). Solving also for the board turned by 90 degrees about its normal moves the
  // singularity away; all candidates are refined and the best kept, so neither solve has to be
  // trusted. When every rotation of the first solve is well away from 180 degrees (most boards:
  // the second solve would give the same two poses again) the second is skipped.
  constexpr double kSingularityMarginRad = 30.0 * std::numbers::pi / 180.0;
  int good = 0;
  bool nearSingular = false;
  for (int attempt = 0; attempt < 2; ++attempt) {
    const bool turned = attempt == 1;
    if (turned && !nearSingular && good > 0) break;
    rvecs_.clear();
    tvecs_.clear();
    const int solutions =
        cv::solvePnPGeneric(turned ? turnedObjectPoints_ : objectPoints_, canonical_, k, dist,
                            rvecs_, tvecs_, false, cv::SOLVEPNP_IPPE);
    for (int s = 0; s < std::min(solutions, 2); ++s) {
      cv::Vec3d r, t;
      rvecs_[s].convertTo(r, CV_64F);
      tvecs_[s].convertTo(t, CV_64F);
      if (!(cv::norm(r) <= std::numbers::pi - kSingularityMarginRad)) nearSingular = true;
      if (!(cv::norm(r) <= std::numbers::pi + 1e-6) || !std::isfinite(cv::norm(t))) continue;
      Pose p = Pose::fromRvecTvec(r.val, t.val);
      // p maps turned points Rz(90) P; the board's own pose is p * Rz(90).
      if (turned) {
        p.orientation = p.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(
                                            std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));
      }
      out[good++] = p;
    }
  }
  return good;
}

double CheckerboardTracker::squareContrast(const cv::Mat& gray,
                                           const std::vector<cv::Point2f>& corners) const {
  return squareContrastOf(gray, corners, board_.innerCornersX, board_.innerCornersY);
}

}  // namespace edgetrack
