// SPDX-License-Identifier: Apache-2.0
// Pose from tag corners: candidates refined by LM, the planar ambiguity resolved and measured.
#include "tracker/apriltag_pose.h"

#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <numbers>

#include "tracker/apriltag_internal.h"
#include "tracker/distortion.h"
#include "tracker/pose_solver.h"

namespace edgetrack {
namespace {

// Two refined candidates closer than this are one solution, not an alternative.
constexpr double kDistinctRad = 0.1 * std::numbers::pi / 180;

// RMS residual of `pose` in pixels of the normalised plane scaled by fx, fy (no distortion).
double rmsNormalisedPx(const Pose& pose, const Eigen::Vector3d* points,
                       const Eigen::Vector2d* normalised, int count, const CameraModel& camera) {
  const Eigen::Matrix3d r = pose.orientation.toRotationMatrix();
  double sum = 0;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d c = r * points[i] + pose.positionM;
    if (!(c.z() > 0)) return std::numeric_limits<double>::infinity();
    const Eigen::Vector2d d = c.head<2>() / c.z() - normalised[i];
    sum += camera.fx * camera.fx * d.x() * d.x() + camera.fy * camera.fy * d.y() * d.y();
  }
  return std::sqrt(sum / count);
}

}  // namespace

bool projectPoints(const CameraModel& camera, const Pose& pose, const Eigen::Vector3d* points,
                   int count, Eigen::Vector2d* pixels) {
  const Eigen::Matrix3d r = pose.orientation.toRotationMatrix();
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d c = r * points[i] + pose.positionM;
    if (!(c.z() > 1e-6)) return false;
    pixels[i] = distortToPixel(camera, c.head<2>() / c.z());
    if (!pixels[i].allFinite()) return false;
  }
  return true;
}

double tagCellPx(const std::array<Eigen::Vector2d, 4>& corners, int widthAtBorder) {
  double sum = 0;
  for (int k = 0; k < 4; ++k) {
    sum += (corners[static_cast<std::size_t>((k + 1) & 3)] - corners[static_cast<std::size_t>(k)])
               .norm();
  }
  return sum / 4 / widthAtBorder;
}

bool solveCandidates(const CameraModel& camera, const Eigen::Vector3d* points,
                     const Eigen::Vector2d* pixels, int count, Pose* candidates, int candidateCount,
                     const Pose* prior, const AprilTagOptions& options, Eigen::Vector2d* normalised,
                     TargetObservation& out) {
  if (count < 4 || candidateCount <= 0) return false;
  candidateCount = std::min(candidateCount, kMaxPoseCandidates);
  for (int i = 0; i < count; ++i) {
    normalised[i] = undistortFromPixel(camera, pixels[i]);
    if (!normalised[i].allFinite()) return false;
  }
  PoseSolverResult results[kMaxPoseCandidates];
  double errors[kMaxPoseCandidates];
  double startErrors[kMaxPoseCandidates];  // before refinement
  int best = -1;
  for (int s = 0; s < candidateCount; ++s) {
    errors[s] = std::numeric_limits<double>::infinity();
    startErrors[s] = rmsNormalisedPx(candidates[s], points, normalised, count, camera);
    if (!refinePose(points, normalised, static_cast<std::size_t>(count), camera.fx, camera.fy,
                    candidates[s], &results[s])) {
      continue;
    }
    // A pose with points behind the camera can fit the image too: never a candidate.
    bool inFront = true;
    const Eigen::Matrix3d r = candidates[s].orientation.toRotationMatrix();
    for (int i = 0; i < count && inFront; ++i)
      inFront = (r * points[i] + candidates[s].positionM).z() > 0;
    if (!inFront) continue;
    errors[s] = results[s].rmsPx;
    if (best < 0 || errors[s] < errors[best]) best = s;
  }
  if (best < 0 || !std::isfinite(errors[best])) return false;
  int second = -1;
  for (int s = 0; s < candidateCount; ++s) {
    if (s == best || !std::isfinite(errors[s])) continue;
    if (rotationAngleBetween(candidates[s].orientation, candidates[best].orientation) <
        kDistinctRad) {
      continue;
    }
    if (second < 0 || errors[s] < errors[second]) second = s;
  }
  int chosen = best;
  double ratio = 0;  // 0: no alternative
  if (second < 0) {
    // The other start slid into the same minimum (a face-on tag: the two planar solutions
    // coincide): its error before refinement says how close to ambiguous the view is.
    double other = std::numeric_limits<double>::infinity();
    for (int s = 0; s < candidateCount; ++s) {
      if (s != best && std::isfinite(errors[s])) other = std::min(other, startErrors[s]);
    }
    if (std::isfinite(other)) ratio = other > errors[best] ? errors[best] / other : 1.0;
  }
  if (second >= 0) {
    const double lo = errors[best];
    const double hi = errors[second];
    ratio = hi > 0 ? lo / hi : 1.0;
    // Nearly as good: the previous pose decides (a tag does not flip between frames).
    if (prior != nullptr && ratio > options.ambiguityRatio &&
        rotationAngleBetween(candidates[second].orientation, prior->orientation) <
            rotationAngleBetween(candidates[best].orientation, prior->orientation)) {
      chosen = second;
    }
    const int other = chosen == best ? second : best;
    const double angleDeg =
        rotationAngleBetween(candidates[chosen].orientation, candidates[other].orientation) * 180 /
        std::numbers::pi;
    if (ratio > options.ambiguityRatio && angleDeg > options.ambiguityMinAngleDeg) {
      out.flags |= obsflags::kAmbiguous;
    }
  }
  const Pose& pose = candidates[chosen];
  if (!pose.positionM.allFinite() || !pose.orientation.coeffs().allFinite()) return false;
  const Eigen::Matrix3d rot = pose.orientation.toRotationMatrix();
  if (std::abs(rot.determinant() - 1.0) > 1e-6) return false;
  // The reported error is measured in the image, through the distortion.
  double sum = 0;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d c = rot * points[i] + pose.positionM;
    if (!(c.z() > 0)) return false;
    const Eigen::Vector2d px = distortToPixel(camera, c.head<2>() / c.z());
    sum += (px - pixels[i]).squaredNorm();
  }
  out.reprojectionErrorPx = std::sqrt(sum / count);
  out.cornerCount = static_cast<uint16_t>(count);
  out.ambiguity = ratio;
  if (!std::isfinite(out.reprojectionErrorPx)) return false;
  if (results[chosen].converged) out.flags |= obsflags::kRefined;
  if (out.reprojectionErrorPx > options.maxReprojectionErrorPx) {
    out.flags |= obsflags::kHighReprojection;
    return false;
  }
  out.pose = pose;
  // One tag's four corners leave the fit two degrees of freedom, and its edges are fitted so
  // well that those residuals say nothing of the pose's error: the test bed found errors of up to
  // 100 times the covariance's sigma on single tags near face-on (docs/ACCURACY.md, covariance).
  // Unknown, then, rather than wrong. Several tags check each other: their covariance held.
  out.covarianceValid = results[chosen].covarianceValid && count > 4;
  out.covariance = results[chosen].covariance;
  out.flags |= obsflags::kFound;
  return true;
}

bool solveSquarePose(const CameraModel& camera, const std::array<Eigen::Vector2d, 4>& corners,
                     const std::array<Eigen::Vector3d, 4>& points, double sizeM,
                     const AprilTagOptions& options, const Pose* warm, const Pose* prior,
                     TargetObservation& out) {
  Pose candidates[kMaxPoseCandidates];
  int n = 0;
  if (warm != nullptr) {
    candidates[n++] = *warm;
    candidates[n++] = mirroredPlanarPose(*warm, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  } else {
    std::array<Eigen::Vector2d, 4> normalised;
    for (int k = 0; k < 4; ++k) {
      normalised[static_cast<std::size_t>(k)] =
          undistortFromPixel(camera, corners[static_cast<std::size_t>(k)]);
    }
    n = ippeSquareCandidates(normalised, sizeM, candidates);
  }
  std::array<Eigen::Vector2d, 4> scratch;
  return solveCandidates(camera, points.data(), corners.data(), 4, candidates, n, prior, options,
                         scratch.data(), out);
}

bool squarePoseCovariance(const CameraModel& camera, const Pose& pose,
                          const std::array<Eigen::Vector3d, 4>& points,
                          const Eigen::Matrix<double, 8, 8>& cornerCovariance,
                          std::array<double, 36>& covariance) {
  // d(corner pixels) / d(x, y, z, rx, ry, rz), central differences; R' = Exp(r) R as published.
  constexpr double kStep = 1e-6;  // m, rad
  Eigen::Matrix<double, 8, 6> j;
  for (int k = 0; k < 6; ++k) {
    std::array<Eigen::Vector2d, 4> plus, minus;
    for (int sign = -1; sign <= 1; sign += 2) {
      Pose moved = pose;
      if (k < 3) {
        moved.positionM[k] += sign * kStep;
      } else {
        moved.orientation =
            Eigen::Quaterniond(Eigen::AngleAxisd(sign * kStep, Eigen::Vector3d::Unit(k - 3))) *
            pose.orientation;
      }
      if (!projectPoints(camera, moved, points.data(), 4, (sign > 0 ? plus : minus).data()))
        return false;
    }
    for (int i = 0; i < 4; ++i) {
      j.block<2, 1>(2 * i, k) =
          (plus[static_cast<std::size_t>(i)] - minus[static_cast<std::size_t>(i)]) / (2 * kStep);
    }
  }
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(j.transpose() * j);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
  // The least-squares pose moves by (J^T J)^-1 J^T dc for a corner error dc.
  const Eigen::Matrix<double, 6, 8> a = ldlt.solve(j.transpose());
  Eigen::Matrix<double, 6, 6> c = a * cornerCovariance * a.transpose();
  c = (0.5 * (c + c.transpose())).eval();
  if (!c.allFinite()) return false;
  for (int r = 0; r < 6; ++r) {
    for (int q = 0; q < 6; ++q) covariance[static_cast<std::size_t>(r * 6 + q)] = c(r, q);
  }
  return true;
}

}  // namespace edgetrack
