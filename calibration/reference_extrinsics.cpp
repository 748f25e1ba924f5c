// SPDX-License-Identifier: Apache-2.0
// Extrinsics from a target at a known world pose: the frames' poses averaged on SE(3), composed.
#include "calibration/reference_extrinsics.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include "tracker/observation.h"

namespace edgetrack {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

Eigen::Quaterniond karcherMean(const std::vector<Pose>& poses, std::size_t begin, std::size_t end) {
  // Start: the principal eigenvector of sum q q^T, blind to each quaternion's sign.
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  for (std::size_t i = begin; i < end; ++i) {
    const Eigen::Vector4d q = poses[i].orientation.normalized().coeffs();
    m += q * q.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(m);
  Eigen::Quaterniond mean(eig.eigenvectors().col(3));  // coeffs order x y z w, as Eigen's
  mean.normalize();
  // Then Gauss-Newton on the sum of squared geodesic distances: each step the mean of the
  // rotation vectors from the current mean, which converges in a few steps for any spread a
  // still target can have.
  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::Vector3d step = Eigen::Vector3d::Zero();
    for (std::size_t i = begin; i < end; ++i) {
      step += rotationVector(poses[i].orientation.normalized() * mean.conjugate());
    }
    step /= static_cast<double>(end - begin);
    mean = (quaternionFromRotationVector(step) * mean).normalized();
    if (step.norm() < 1e-15) break;
  }
  return mean;
}

Eigen::Vector3d meanPosition(const std::vector<Pose>& poses, std::size_t begin, std::size_t end) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = begin; i < end; ++i) sum += poses[i].positionM;
  return sum / static_cast<double>(end - begin);
}

}  // namespace

Eigen::Vector3d rotationVector(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd aa(q.normalized());  // angle in [0, pi]
  return aa.angle() * aa.axis();
}

Eigen::Quaterniond quaternionFromRotationVector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-300) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, v / angle));
}

PoseAverage averagePoses(const std::vector<Pose>& poses) {
  PoseAverage out;
  const std::size_t n = poses.size();
  out.count = static_cast<int>(n);
  if (n == 0) return out;
  out.mean.positionM = meanPosition(poses, 0, n);
  out.mean.orientation = karcherMean(poses, 0, n);
  double sumSq = 0, angleSq = 0;
  Eigen::Vector3d axisSq = Eigen::Vector3d::Zero();
  for (const Pose& p : poses) {
    Eigen::Matrix<double, 6, 1> v;
    v.head<3>() = p.positionM - out.mean.positionM;
    v.tail<3>() = rotationVector(p.orientation.normalized() * out.mean.orientation.conjugate());
    out.sampleCovariance += v * v.transpose();
    axisSq += v.head<3>().cwiseAbs2();
    sumSq += v.head<3>().squaredNorm();
    angleSq += v.tail<3>().squaredNorm();
    out.maxPositionDeviationM = std::max(out.maxPositionDeviationM, v.head<3>().norm());
    out.maxAngleDeviationRad = std::max(out.maxAngleDeviationRad, v.tail<3>().norm());
  }
  if (n > 1) {
    const double dof = static_cast<double>(n - 1);
    out.sampleCovariance /= dof;
    out.positionStdM = (axisSq / dof).cwiseSqrt();
    out.positionSpreadM = std::sqrt(sumSq / dof);
    out.angleSpreadRad = std::sqrt(angleSq / dof);
    const std::size_t half = n / 2;
    out.driftPositionM = (meanPosition(poses, 0, half) - meanPosition(poses, half, n)).norm();
    out.driftAngleRad =
        rotationAngleBetween(karcherMean(poses, 0, half), karcherMean(poses, half, n));
  } else {
    out.sampleCovariance.setZero();
  }
  return out;
}

PoseWithCovariance worldFromCameraOf(const Pose& worldFromTarget, const Matrix6d& targetCovariance,
                                     const Pose& cameraFromTarget,
                                     const Matrix6d& measurementCovariance) {
  const Eigen::Quaterniond qWorldCamera = (worldFromTarget.orientation.normalized() *
                                           cameraFromTarget.orientation.normalized().conjugate())
                                              .normalized();
  const Eigen::Matrix3d r = qWorldCamera.toRotationMatrix();
  // The target's origin seen from the camera, in world axes: the lever arm of every rotation
  // error.
  const Eigen::Vector3d lever = r * cameraFromTarget.positionM;
  PoseWithCovariance out;
  out.pose.orientation = qWorldCamera;
  out.pose.positionM = worldFromTarget.positionM - lever;
  // R_wc = R_wt R_ct^T and t_wc = t_wt - R_wc t_ct. A measurement error (dp, dth) in the camera
  // frame, R_ct' = exp(dth) R_ct, gives R_wc' = exp(-R_wc dth) R_wc and t_wc' = t_wc - R_wc dp
  // - [lever]x R_wc dth. A target error (dq, dphi) in the world gives R_wc' = exp(dphi) R_wc and
  // t_wc' = t_wc + dq + [lever]x dphi.
  Matrix6d jm = Matrix6d::Zero();
  jm.topLeftCorner<3, 3>() = -r;
  jm.topRightCorner<3, 3>() = -skew(lever) * r;
  jm.bottomRightCorner<3, 3>() = -r;
  Matrix6d jt = Matrix6d::Identity();
  jt.topRightCorner<3, 3>() = skew(lever);
  out.covariance =
      jm * measurementCovariance * jm.transpose() + jt * targetCovariance * jt.transpose();
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose()).eval();
  return out;
}

std::optional<ReferenceResult> estimateReferenceExtrinsics(const Pose& worldFromTarget,
                                                           const Matrix6d& targetCovariance,
                                                           const std::vector<PoseSample>& samples,
                                                           const ReferenceOptions& options,
                                                           std::string* error) {
  const auto fail = [&](std::string why) -> std::optional<ReferenceResult> {
    if (error != nullptr) *error = std::move(why);
    return std::nullopt;
  };
  std::vector<Pose> poses;
  Matrix6d meanCovariance = Matrix6d::Zero();
  int withCovariance = 0;
  for (const PoseSample& s : samples) {
    if ((s.flags & obsflags::kFound) == 0) {
      return fail(fmt::format("{}: the target was not found", s.name));
    }
    if ((s.flags & obsflags::kAmbiguous) != 0) {
      return fail(fmt::format(
          "{}: the pose is ambiguous (the tracker could not tell the two planar solutions apart): "
          "tilt the target away from facing the camera, or bring it nearer",
          s.name));
    }
    poses.push_back(s.cameraFromTarget);
    if (s.covarianceValid) {
      meanCovariance += s.covariance;
      ++withCovariance;
    }
  }
  if (static_cast<int>(poses.size()) < options.minFrames) {
    return fail(fmt::format("only {} frames with the target; at least {} are needed", poses.size(),
                            options.minFrames));
  }
  ReferenceResult result;
  result.cameraFromTarget = averagePoses(poses);
  const PoseAverage& a = result.cameraFromTarget;
  const double positionLimit = options.maxSpreadM;
  const double angleLimit = options.maxSpreadRad;
  if (a.positionSpreadM > positionLimit || a.angleSpreadRad > angleLimit) {
    return fail(fmt::format(
        "the target moved: its poses spread {:.3f} mm and {:.4f} degree (standard deviation), "
        "more than the {:.3f} mm / {:.4f} degree allowed",
        a.positionSpreadM * 1e3, a.angleSpreadRad * kRadToDeg, positionLimit * 1e3,
        angleLimit * kRadToDeg));
  }
  if (a.driftPositionM > positionLimit || a.driftAngleRad > angleLimit) {
    return fail(fmt::format(
        "the target moved: the mean of the first half of the frames is {:.3f} mm and {:.4f} "
        "degree from that of the second half, more than the {:.3f} mm / {:.4f} degree allowed",
        a.driftPositionM * 1e3, a.driftAngleRad * kRadToDeg, positionLimit * 1e3,
        angleLimit * kRadToDeg));
  }
  const double n = static_cast<double>(poses.size());
  result.framesWithCovariance = withCovariance;
  result.measurementCovariance =
      withCovariance > 0 ? Matrix6d(meanCovariance / withCovariance + a.sampleCovariance / n)
                         : Matrix6d(a.sampleCovariance * (1.0 + 1.0 / n));
  result.worldFromCamera =
      worldFromCameraOf(worldFromTarget, targetCovariance, a.mean, result.measurementCovariance);
  return result;
}

}  // namespace edgetrack
