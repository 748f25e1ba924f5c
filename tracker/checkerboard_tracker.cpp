// SPDX-License-Identifier: Apache-2.0
// Finds one checkerboard in a gray image and estimates its pose by IPPE and LM refinement.
#include "tracker/checkerboard_tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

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

}  // namespace

std::string CheckerboardOptions::validate() const {
  if (!(maxReprojectionErrorPx > 0) || !std::isfinite(maxReprojectionErrorPx))
    return fmt::format("maxReprojectionErrorPx must be > 0, got {}", maxReprojectionErrorPx);
  if (!(ambiguityRatio > 0 && ambiguityRatio <= 1))
    return fmt::format("ambiguityRatio must be in (0, 1], got {}", ambiguityRatio);
  if (!(ambiguityMinAngleDeg >= 0))
    return fmt::format("ambiguityMinAngleDeg must be >= 0, got {}", ambiguityMinAngleDeg);
  if (!(minColourContrast > 0) || !std::isfinite(minColourContrast))
    return fmt::format("minColourContrast must be > 0 grey levels, got {}", minColourContrast);
  if (!(subPixWindowFraction > 0 && subPixWindowFraction < 1))
    return fmt::format("subPixWindowFraction must be in (0, 1), got {}", subPixWindowFraction);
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
      refiner_(board.innerCornersX, board.innerCornersY) {
  const auto n = static_cast<std::size_t>(board.cornerCount());
  for (const cv::Point3f& p : objectPoints_) {
    targetPoints_.emplace_back(p.x, p.y, p.z);
    turnedObjectPoints_.emplace_back(-p.y, p.x, p.z);  // Rz(90) p
  }
  canonicalD_.reserve(n);
  normalisedCv_.reserve(n);
  normalised_.resize(n);
  corners_.reserve(n);
  canonical_.reserve(n);
  projected_.reserve(n);
}

void CheckerboardTracker::process(const cv::Mat& gray, const CameraModel& camera,
                                  TargetObservation& out) {
  const auto start = std::chrono::steady_clock::now();
  out = TargetObservation{};
  out.targetId = id_;
  out.kind = TargetKind::kCheckerboard;
  try {
    if (!detect(gray, camera, out)) out.found = false;
  } catch (const std::exception&) {
    // cv::Exception (or bad_alloc) from OpenCV on a pathological image: report not found.
    out.found = false;
  }
  if (!out.found) {
    out.flags &= ~obsflags::kFound;
    out.pose = Pose{};
    out.covarianceValid = false;
  }
  out.processingUs =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
}

bool CheckerboardTracker::detect(const cv::Mat& gray, const CameraModel& camera,
                                 TargetObservation& out) {
  if (gray.empty() || gray.type() != CV_8UC1) return false;
  if (gray.cols != camera.width || gray.rows != camera.height) {
    out.flags |= obsflags::kCalibrationMismatch;
    return false;
  }
  const int nx = board_.innerCornersX;
  const int ny = board_.innerCornersY;
  // FAST_CHECK rejects frames without a board in a few ms instead of ~150 ms.
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE |
                    (options_.fastCheck ? cv::CALIB_CB_FAST_CHECK : 0);
  corners_.clear();
  if (!cv::findChessboardCorners(gray, cv::Size(nx, ny), corners_, flags)) return false;
  if (corners_.size() != static_cast<std::size_t>(nx * ny)) return false;

  // The window must stay inside the four squares around each corner, so it scales with the
  // smallest spacing the board shows (foreshortened or far boards have small squares).
  double minSpacing = std::numeric_limits<double>::infinity();
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const cv::Point2f& p = corners_[static_cast<std::size_t>(j * nx + i)];
      if (i + 1 < nx) minSpacing = std::min(minSpacing, cv::norm(corners_[j * nx + i + 1] - p));
      if (j + 1 < ny) minSpacing = std::min(minSpacing, cv::norm(corners_[(j + 1) * nx + i] - p));
    }
  }
  if (!std::isfinite(minSpacing) || minSpacing < 2) return false;
  const int half =
      std::clamp(static_cast<int>(std::lround(options_.subPixWindowFraction * minSpacing)),
                 options_.minSubPixHalfWindow, options_.maxSubPixHalfWindow);
  cv::cornerSubPix(gray, corners_, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));

  if (!canonicalise(gray)) return false;
  // cornerSubPix leaves ~0.05 px per corner; fitting whole grid lines takes that to ~0.001 px on
  // clean frames. When the lines cannot be fitted the cornerSubPix corners stand.
  if (options_.gridRefinement && refiner_.refine(gray, camera, canonical_)) {
    out.flags |= obsflags::kGridRefined;
  }

  const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  const cv::Matx<double, 5, 1> dist(camera.distortion[0], camera.distortion[1],
                                    camera.distortion[2], camera.distortion[3],
                                    camera.distortion[4]);
  // IPPE returns both planar solutions; the wrong one can win by a hair on a facing or far board,
  // so refine each and keep the better.
  Pose candidates[2];
  const int solutions = solveIppe(k, dist, candidates);
  if (solutions <= 0) return false;
  // Our own refinement rather than solvePnPRefineLM: that one works on the rotation vector and
  // stalls near 180 degrees of rotation (a board rolled upside down), leaving ~1 px of error.
  // In double: float normalised coordinates would cost ~1e-4 px.
  canonicalD_.resize(canonical_.size());
  for (std::size_t n = 0; n < canonical_.size(); ++n) canonicalD_[n] = canonical_[n];
  cv::undistortPoints(canonicalD_, normalisedCv_, k, dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-14));
  for (std::size_t n = 0; n < normalisedCv_.size(); ++n) {
    normalised_[n] = Eigen::Vector2d(normalisedCv_[n].x, normalisedCv_[n].y);
  }
  PoseSolverResult results[2];
  double errors[2] = {std::numeric_limits<double>::infinity(),
                      std::numeric_limits<double>::infinity()};
  const int used = std::min(solutions, 2);
  for (int s = 0; s < used; ++s) {
    if (!refinePose(targetPoints_.data(), normalised_.data(), targetPoints_.size(), camera.fx,
                    camera.fy, candidates[s], &results[s])) {
      continue;
    }
    errors[s] = results[s].rmsPx;
  }
  const int best = errors[1] < errors[0] ? 1 : 0;
  if (!std::isfinite(errors[best])) return false;
  if (used == 2 && std::isfinite(errors[1 - best]) && errors[best] > 0 &&
      errors[best] / errors[1 - best] > options_.ambiguityRatio &&
      rotationAngleBetween(candidates[0].orientation, candidates[1].orientation) * 180.0 /
              std::numbers::pi >
          options_.ambiguityMinAngleDeg) {
    out.flags |= obsflags::kAmbiguous;
  }
  const Pose& pose = candidates[best];
  if (!pose.positionM.allFinite() || !pose.orientation.coeffs().allFinite()) return false;

  // The reported error is measured in the image itself, through the distortion.
  double rvec[3], tvec[3];
  pose.toRvecTvec(rvec, tvec);
  cv::projectPoints(objectPoints_, cv::Vec3d(rvec), cv::Vec3d(tvec), k, dist, projected_);
  out.reprojectionErrorPx = rmsError(projected_, canonical_);
  out.cornerCount = static_cast<uint16_t>(canonical_.size());
  if (!std::isfinite(out.reprojectionErrorPx)) return false;
  if (results[best].converged) out.flags |= obsflags::kRefined;
  if (out.reprojectionErrorPx > options_.maxReprojectionErrorPx) {
    out.flags |= obsflags::kHighReprojection;
    return false;
  }
  const Eigen::Matrix3d rot = pose.orientation.toRotationMatrix();
  if (std::abs(rot.determinant() - 1.0) > 1e-6) return false;
  // Every corner, not only the origin, must lie in front of the camera.
  for (const Eigen::Vector3d& p : targetPoints_) {
    if (!((rot * p + pose.positionM).z() > 0)) return false;
  }
  out.pose = pose;
  out.covarianceValid = results[best].covarianceValid;
  out.covariance = results[best].covariance;
  out.found = true;
  out.flags |= obsflags::kFound;
  return true;
}

int CheckerboardTracker::solveIppe(const cv::Matx33d& k, const cv::Matx<double, 5, 1>& dist,
                                   Pose out[2]) {
  // OpenCV 4.6's IPPE converts its rotations to rotation vectors and returns garbage (|r| ~ 1e6)
  // for rotations of exactly 180 degrees, e.g. a board rolled upside down and tilted. Solving for
  // the board turned by 90 degrees about its normal moves that singularity away; compose back.
  for (int attempt = 0; attempt < 2; ++attempt) {
    const bool turned = attempt == 1;
    rvecs_.clear();
    tvecs_.clear();
    const int solutions =
        cv::solvePnPGeneric(turned ? turnedObjectPoints_ : objectPoints_, canonical_, k, dist,
                            rvecs_, tvecs_, false, cv::SOLVEPNP_IPPE);
    int good = 0;
    for (int s = 0; s < std::min(solutions, 2); ++s) {
      cv::Vec3d r, t;
      rvecs_[s].convertTo(r, CV_64F);
      tvecs_[s].convertTo(t, CV_64F);
      if (!(cv::norm(r) <= std::numbers::pi + 1e-6) || !std::isfinite(cv::norm(t))) continue;
      Pose p = Pose::fromRvecTvec(r.val, t.val);
      // p maps turned points Rz(90) P; the board's own pose is p * Rz(90).
      if (turned) {
        p.orientation = p.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(
                                            std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));
      }
      out[good++] = p;
    }
    if (good > 0) return good;
  }
  return 0;
}

bool CheckerboardTracker::canonicalise(const cv::Mat& gray) {
  const int nx = board_.innerCornersX;
  const int ny = board_.innerCornersY;
  const auto at = [&](int i, int j) -> const cv::Point2f& {
    return corners_[static_cast<std::size_t>(j * nx + i)];
  };

  // The printed face is seen un-mirrored, so the board's x step cross y step is positive in image
  // coordinates (y down). Identity and reversal keep the detected handedness, the two flips
  // invert it: this keeps one of the two pairs.
  const cv::Point2f xv = at(nx - 1, 0) - at(0, 0);
  const cv::Point2f yv = at(0, ny - 1) - at(0, 0);
  const double cross = static_cast<double>(xv.x) * yv.y - static_cast<double>(xv.y) * yv.x;
  if (!(std::abs(cross) > 1.0)) return false;
  const bool keepHandedness = cross > 0;

  // Colour decides within the pair. Every interior square votes: the one between detected corners
  // (a, b) and (a+1, b+1) is canonical square (a+1, b+1) under the identity ordering, dark when
  // a + b is even; reversal (and, since nx + ny is odd, exactly one of the flips) inverts that.
  double sum[2] = {0, 0};
  int count[2] = {0, 0};
  constexpr float kSamples[3] = {0.3f, 0.5f, 0.7f};
  for (int b = 0; b + 1 < ny; ++b) {
    for (int a = 0; a + 1 < nx; ++a) {
      const cv::Point2f& p00 = at(a, b);
      const cv::Point2f& p10 = at(a + 1, b);
      const cv::Point2f& p01 = at(a, b + 1);
      const cv::Point2f& p11 = at(a + 1, b + 1);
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
  if (count[0] == 0 || count[1] == 0) return false;
  // Positive when the squares dark under the detected ordering's identity reading are dark.
  const double contrast = sum[1] / count[1] - sum[0] / count[0];
  if (!(std::abs(contrast) >= options_.minColourContrast)) return false;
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
  canonical_.resize(corners_.size());
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int si = flipI ? nx - 1 - i : i;
      const int sj = flipJ ? ny - 1 - j : j;
      canonical_[static_cast<std::size_t>(j * nx + i)] = at(si, sj);
    }
  }
  return true;
}

}  // namespace edgetrack
