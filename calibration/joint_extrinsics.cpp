// SPDX-License-Identifier: Apache-2.0
// Several cameras' extrinsics at once from one board moved through their shared volume (Ceres).
#include "calibration/joint_extrinsics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <fmt/format.h>
#include <opencv2/calib3d.hpp>

#include "calibration/reference_extrinsics.h"
#include "tracker/checkerboard_tracker.h"
#include "tracker/observation.h"

namespace edgetrack {
namespace {

using Block = std::array<double, 6>;  // rotation vector, then translation

Block blockOf(const Pose& p) {
  const Eigen::Vector3d r = rotationVector(p.orientation);
  return {r.x(), r.y(), r.z(), p.positionM.x(), p.positionM.y(), p.positionM.z()};
}

Pose poseOf(const Block& b) {
  Pose p;
  p.orientation = quaternionFromRotationVector(Eigen::Vector3d(b[0], b[1], b[2]));
  p.positionM = Eigen::Vector3d(b[3], b[4], b[5]);
  return p;
}

Pose inverse(const Pose& p) { return Pose::fromIsometry(p.isometry().inverse()); }
Pose compose(const Pose& a, const Pose& b) {
  return Pose::fromIsometry(a.isometry() * b.isometry());
}

// One board corner seen by one camera: camera_from_reference (the camera's block) times
// reference_from_target (the frame's block) times the corner, projected by a pinhole and
// compared with the undistorted observation, in pixels.
struct CornerCost {
  CornerCost(const Eigen::Vector3d& corner, const Eigen::Vector2d& observed, double fx, double fy)
      : corner_(corner), observed_(observed), fx_(fx), fy_(fy) {}

  template <typename T>
  bool operator()(const T* camera, const T* target, T* residual) const {
    const T x[3] = {T(corner_.x()), T(corner_.y()), T(corner_.z())};
    T inReference[3];
    ceres::AngleAxisRotatePoint(target, x, inReference);
    for (int i = 0; i < 3; ++i) inReference[i] += target[3 + i];
    T inCamera[3];
    ceres::AngleAxisRotatePoint(camera, inReference, inCamera);
    for (int i = 0; i < 3; ++i) inCamera[i] += camera[3 + i];
    residual[0] = T(fx_) * (inCamera[0] / inCamera[2] - T(observed_.x()));
    residual[1] = T(fy_) * (inCamera[1] / inCamera[2] - T(observed_.y()));
    return true;
  }

  Eigen::Vector3d corner_;
  Eigen::Vector2d observed_;  // normalised image coordinates
  double fx_, fy_;
};

// Squared pixel residuals of one sighting at the blocks' current values.
double sumSquares(const std::vector<Eigen::Vector3d>& corners,
                  const std::vector<Eigen::Vector2d>& normalised, const CameraModel& camera,
                  const Block& cameraBlock, const Block& targetBlock) {
  double sum = 0;
  for (std::size_t k = 0; k < corners.size(); ++k) {
    const CornerCost cost(corners[k], normalised[k], camera.fx, camera.fy);
    double r[2];
    cost(cameraBlock.data(), targetBlock.data(), r);
    sum += r[0] * r[0] + r[1] * r[1];
  }
  return sum;
}

// The covariance of the camera's block (rotation vector and translation of camera_from_reference)
// mapped to reference_from_camera in the convention of fusion/extrinsics.h, by a numerical
// Jacobian.
Matrix6d toExtrinsicsCovariance(const Block& block, const double covariance[36]) {
  const Pose base = inverse(poseOf(block));
  Matrix6d j;
  for (int k = 0; k < 6; ++k) {
    const double h = 1e-7;
    Block plus = block, minus = block;
    plus[static_cast<std::size_t>(k)] += h;
    minus[static_cast<std::size_t>(k)] -= h;
    const Pose a = inverse(poseOf(plus));
    const Pose b = inverse(poseOf(minus));
    j.block<3, 1>(0, k) = (a.positionM - b.positionM) / (2 * h);
    j.block<3, 1>(3, k) = (rotationVector(a.orientation * base.orientation.conjugate()) -
                           rotationVector(b.orientation * base.orientation.conjugate())) /
                          (2 * h);
  }
  const Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> c(covariance);
  Matrix6d out = j * c * j.transpose();
  return 0.5 * (out + out.transpose());
}

}  // namespace

bool sightBoard(CheckerboardTracker& tracker, const cv::Mat& gray, const CameraModel& camera,
                BoardSighting& out) {
  tracker.reset();  // still images: nothing carries over
  TargetObservation obs;
  tracker.process(gray, camera, obs);
  if (!obs.found || (obs.flags & obsflags::kAmbiguous) != 0) return false;
  const auto& corners = tracker.corners();
  if (static_cast<int>(corners.size()) != tracker.board().cornerCount()) return false;
  out.cornersPx.clear();
  for (const cv::Point2f& c : corners) out.cornersPx.emplace_back(c.x, c.y);
  out.cameraFromTarget = obs.pose;
  return true;
}

std::optional<JointResult> solveJointExtrinsics(const std::vector<CameraModel>& cameras,
                                                const BoardSpec& board,
                                                const std::vector<BoardSighting>& sightings,
                                                int frameCount, const JointOptions& options,
                                                std::string* error) {
  const auto fail = [&](std::string why) -> std::optional<JointResult> {
    if (error != nullptr) *error = std::move(why);
    return std::nullopt;
  };
  const int nc = static_cast<int>(cameras.size());
  const int ref = options.referenceCamera;
  if (nc < 2) return fail("at least two cameras are needed");
  if (ref < 0 || ref >= nc) return fail("the reference camera is not one of the cameras");
  std::vector<Eigen::Vector3d> corners;
  for (const cv::Point3f& p : board.objectPoints()) corners.emplace_back(p.x, p.y, p.z);

  // Sightings by frame; frames seen by one camera alone constrain nothing.
  std::vector<std::vector<int>> byFrame(static_cast<std::size_t>(frameCount));
  for (std::size_t s = 0; s < sightings.size(); ++s) {
    const BoardSighting& b = sightings[s];
    if (b.camera < 0 || b.camera >= nc || b.frame < 0 || b.frame >= frameCount)
      return fail(fmt::format("sighting {}: camera or frame out of range", s));
    if (b.cornersPx.size() != corners.size())
      return fail(fmt::format("sighting {}: {} corners, the board has {}", s, b.cornersPx.size(),
                              corners.size()));
    byFrame[static_cast<std::size_t>(b.frame)].push_back(static_cast<int>(s));
  }
  std::vector<bool> usable(static_cast<std::size_t>(frameCount));
  for (int f = 0; f < frameCount; ++f) usable[f] = byFrame[f].size() >= 2;

  // Co-visibility and its maximum spanning tree from the reference (Prim).
  std::vector<std::vector<int>> shared(nc, std::vector<int>(nc, 0));
  for (int f = 0; f < frameCount; ++f) {
    if (!usable[f]) continue;
    for (int a : byFrame[f])
      for (int b : byFrame[f])
        if (sightings[a].camera != sightings[b].camera)
          ++shared[sightings[a].camera][sightings[b].camera];
  }
  JointResult result;
  result.parent.assign(nc, -1);
  result.sharedFrames.assign(nc, 0);
  std::vector<bool> inTree(nc, false);
  std::vector<Pose> cameraFromRef(nc);
  inTree[ref] = true;
  for (int added = 1; added < nc; ++added) {
    int bestIn = -1, bestOut = -1, best = 0;
    for (int a = 0; a < nc; ++a) {
      if (!inTree[a]) continue;
      for (int b = 0; b < nc; ++b) {
        if (!inTree[b] && shared[a][b] > best) {
          best = shared[a][b];
          bestIn = a;
          bestOut = b;
        }
      }
    }
    if (bestOut < 0) {
      std::string missing;
      for (int c = 0; c < nc; ++c)
        if (!inTree[c]) missing += fmt::format("{}{}", missing.empty() ? "" : ", ", c);
      return fail(fmt::format(
          "camera(s) {} never saw the board in the same frame as camera {} or any camera chained "
          "to it",
          missing, ref));
    }
    // child_from_parent = child_from_target * inverse(parent_from_target), averaged over frames.
    std::vector<Pose> relative;
    for (int f = 0; f < frameCount; ++f) {
      if (!usable[f]) continue;
      const BoardSighting* p = nullptr;
      const BoardSighting* c = nullptr;
      for (int s : byFrame[f]) {
        if (sightings[s].camera == bestIn) p = &sightings[s];
        if (sightings[s].camera == bestOut) c = &sightings[s];
      }
      if (p != nullptr && c != nullptr)
        relative.push_back(compose(c->cameraFromTarget, inverse(p->cameraFromTarget)));
    }
    cameraFromRef[bestOut] = compose(averagePoses(relative).mean, cameraFromRef[bestIn]);
    result.parent[bestOut] = bestIn;
    result.sharedFrames[bestOut] = best;
    inTree[bestOut] = true;
  }

  // Parameter blocks and the undistorted observations.
  std::vector<Block> cameraBlocks(nc);
  for (int c = 0; c < nc; ++c) cameraBlocks[c] = blockOf(cameraFromRef[c]);
  std::vector<Block> targetBlocks(static_cast<std::size_t>(frameCount), Block{});
  for (int f = 0; f < frameCount; ++f) {
    if (!usable[f]) continue;
    const BoardSighting& s = sightings[byFrame[f].front()];
    targetBlocks[f] = blockOf(compose(inverse(cameraFromRef[s.camera]), s.cameraFromTarget));
  }
  std::vector<std::vector<Eigen::Vector2d>> normalised(sightings.size());
  for (std::size_t s = 0; s < sightings.size(); ++s) {
    const CameraModel& cam = cameras[sightings[s].camera];
    std::vector<cv::Point2d> in, out;
    for (const Eigen::Vector2d& p : sightings[s].cornersPx) in.emplace_back(p.x(), p.y());
    const cv::Matx33d k(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
    const cv::Matx<double, 5, 1> d(cam.distortion.data());
    cv::undistortPoints(
        in, out, k, d, cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-14));
    for (const cv::Point2d& p : out) normalised[s].emplace_back(p.x, p.y);
  }

  result.frameOutlier.assign(static_cast<std::size_t>(frameCount), false);
  result.frameRmsPx.assign(static_cast<std::size_t>(frameCount),
                           std::numeric_limits<double>::quiet_NaN());
  result.frameWorstSightingRmsPx = result.frameRmsPx;
  std::unique_ptr<ceres::Problem> problem;
  for (int round = 0;; ++round) {
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    problem = std::make_unique<ceres::Problem>(po);
    for (int f = 0; f < frameCount; ++f) {
      if (!usable[f] || result.frameOutlier[f]) continue;
      for (int s : byFrame[f]) {
        const int c = sightings[s].camera;
        for (std::size_t k = 0; k < corners.size(); ++k) {
          auto* cost = new ceres::AutoDiffCostFunction<CornerCost, 2, 6, 6>(
              new CornerCost(corners[k], normalised[s][k], cameras[c].fx, cameras[c].fy));
          problem->AddResidualBlock(cost, new ceres::HuberLoss(options.robustLossPx),
                                    cameraBlocks[c].data(), targetBlocks[f].data());
        }
      }
    }
    for (int c = 0; c < nc; ++c) {
      if (!problem->HasParameterBlock(cameraBlocks[c].data()))
        return fail(fmt::format("camera {} has no sighting left in the frames kept", c));
    }
    problem->SetParameterBlockConstant(cameraBlocks[ref].data());
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.max_num_iterations = 200;
    so.function_tolerance = 1e-14;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-14;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem.get(), &summary);
    result.iterations += static_cast<int>(summary.iterations.size());
    if (!summary.IsSolutionUsable()) return fail("the solver failed: " + summary.BriefReport());

    std::vector<double> sightingRms;
    for (int f = 0; f < frameCount; ++f) {
      if (!usable[f] || result.frameOutlier[f]) continue;
      for (int s : byFrame[f])
        sightingRms.push_back(
            std::sqrt(sumSquares(corners, normalised[s], cameras[sightings[s].camera],
                                 cameraBlocks[sightings[s].camera], targetBlocks[f]) /
                      static_cast<double>(corners.size())));
    }
    std::nth_element(sightingRms.begin(), sightingRms.begin() + sightingRms.size() / 2,
                     sightingRms.end());
    result.outlierLimitPx = std::clamp(options.outlierFactor * sightingRms[sightingRms.size() / 2],
                                       options.minOutlierRmsPx, options.maxFrameRmsPx);
    int dropped = 0;
    for (int f = 0; f < frameCount; ++f) {
      if (!usable[f] || result.frameOutlier[f]) continue;
      double sum = 0, worst = 0;
      for (int s : byFrame[f]) {
        const double sq = sumSquares(corners, normalised[s], cameras[sightings[s].camera],
                                     cameraBlocks[sightings[s].camera], targetBlocks[f]);
        sum += sq;
        worst = std::max(worst, std::sqrt(sq / static_cast<double>(corners.size())));
      }
      result.frameRmsPx[f] =
          std::sqrt(sum / static_cast<double>(byFrame[f].size() * corners.size()));
      result.frameWorstSightingRmsPx[f] = worst;
      if (round < options.maxOutlierRounds && worst > result.outlierLimitPx) {
        result.frameOutlier[f] = true;
        ++dropped;
      }
    }
    if (dropped == 0) break;
    result.outlierFrames += dropped;
  }

  // Statistics over what was kept.
  result.cameraRmsPx.assign(nc, 0);
  result.cameraSightings.assign(nc, 0);
  double total = 0;
  long residuals = 0;
  for (int f = 0; f < frameCount; ++f) {
    if (!usable[f] || result.frameOutlier[f]) continue;
    ++result.framesUsed;
    for (int s : byFrame[f]) {
      const int c = sightings[s].camera;
      const double sq =
          sumSquares(corners, normalised[s], cameras[c], cameraBlocks[c], targetBlocks[f]);
      result.cameraRmsPx[c] += sq;
      ++result.cameraSightings[c];
      total += sq;
      residuals += 2 * static_cast<long>(corners.size());
    }
  }
  for (int c = 0; c < nc; ++c) {
    result.cameraRmsPx[c] =
        result.cameraSightings[c] == 0
            ? 0
            : std::sqrt(result.cameraRmsPx[c] / (result.cameraSightings[c] * corners.size()));
  }
  result.rmsPx = std::sqrt(total / static_cast<double>(residuals / 2));
  const long parameters = 6L * (nc - 1) + 6L * result.framesUsed;
  const double variance =
      residuals > parameters ? total / static_cast<double>(residuals - parameters) : total;

  // Covariances of the free camera blocks, scaled by the residuals' variance.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (int c = 0; c < nc; ++c)
    if (c != ref) pairs.emplace_back(cameraBlocks[c].data(), cameraBlocks[c].data());
  const bool haveCovariance = covariance.Compute(pairs, problem.get());
  result.referenceFromCamera.resize(nc);
  for (int c = 0; c < nc; ++c) {
    result.referenceFromCamera[c].pose = inverse(poseOf(cameraBlocks[c]));
    result.referenceFromCamera[c].pose.orientation.normalize();
    if (c == ref || !haveCovariance) continue;
    double block[36];
    if (covariance.GetCovarianceBlock(cameraBlocks[c].data(), cameraBlocks[c].data(), block)) {
      for (double& v : block) v *= variance;
      result.referenceFromCamera[c].covariance = toExtrinsicsCovariance(cameraBlocks[c], block);
    }
  }
  result.referenceFromTarget.resize(static_cast<std::size_t>(frameCount));
  for (int f = 0; f < frameCount; ++f)
    if (usable[f]) result.referenceFromTarget[f] = poseOf(targetBlocks[f]);
  return result;
}

}  // namespace edgetrack
