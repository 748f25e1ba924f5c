// SPDX-License-Identifier: Apache-2.0
// A fixed-size Levenberg-Marquardt pose refinement, free of the rotation vector's singularity.
#include "tracker/pose_solver.h"

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace edgetrack {
namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

// Smallest eigenvalue over largest of the unit-free normal matrix below which the covariance is
// not reported: the pose is then not observable from these points.
constexpr double kMinReciprocalCondition = 1e-10;

struct Normal {
  Matrix6 h = Matrix6::Zero();
  Vector6 g = Vector6::Zero();
  double cost = 0;
  bool valid = true;
};

// Accumulates J^T J, J^T r and the cost at (r, t). Parameters: (w, dt), with
// p' = Exp(w) R P + t + dt, so dp'/dw = -[R P]x and dp'/dt = I. Written out per entry: each
// point's two Jacobian rows have zeros in known places and J^T J is symmetric, so only its upper
// triangle is summed.
Normal accumulate(const Eigen::Vector3d* points, const Eigen::Vector2d* observed, std::size_t n,
                  double fx, double fy, const Eigen::Matrix3d& r, const Eigen::Vector3d& t,
                  bool withJacobian) {
  Normal out;
  double h[21] = {};  // upper triangle of J^T J, row by row
  double g[6] = {};
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d rp = r * points[k];
    const Eigen::Vector3d p = rp + t;
    if (!(p.z() > 1e-9)) {
      out.valid = false;
      return out;
    }
    const double iz = 1.0 / p.z();
    const double u = p.x() * iz;
    const double v = p.y() * iz;
    const double ex = fx * (u - observed[k].x());
    const double ey = fy * (v - observed[k].y());
    out.cost += ex * ex + ey * ey;
    if (!withJacobian) continue;
    // d(u, v)/dp = iz [[1, 0, -u], [0, 1, -v]], scaled by fx and fy; the rotation columns are
    // -d(u, v)/dp [R P]x.
    const double ax = fx * iz, ay = fy * iz;
    const double x = rp.x(), y = rp.y(), z = rp.z();
    const double a[6] = {-ax * u * y, ax * (z + u * x), -ax * y, ax, 0.0, -ax * u};
    const double b[6] = {-ay * (z + v * y), ay * v * x, ay * x, 0.0, ay, -ay * v};
    int e = 0;
    for (int i = 0; i < 6; ++i) {
      for (int j = i; j < 6; ++j) h[e++] += a[i] * a[j] + b[i] * b[j];
      g[i] += a[i] * ex + b[i] * ey;
    }
  }
  int e = 0;
  for (int i = 0; i < 6; ++i) {
    for (int j = i; j < 6; ++j) {
      out.h(i, j) = h[e];
      out.h(j, i) = h[e++];
    }
    out.g(i) = g[i];
  }
  return out;
}

Eigen::Matrix3d expSo3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

}  // namespace

bool refinePose(const Eigen::Vector3d* targetPoints, const Eigen::Vector2d* normalised,
                std::size_t count, double fx, double fy, Pose& pose, PoseSolverResult* result,
                const PoseSolverOptions& options) {
  if (count < 4) return false;
  Eigen::Matrix3d r = pose.orientation.normalized().toRotationMatrix();
  Eigen::Vector3d t = pose.positionM;
  PoseSolverResult res;
  Normal current = accumulate(targetPoints, normalised, count, fx, fy, r, t, true);
  if (!current.valid) return false;
  double lambda = 1e-3;
  for (res.iterations = 0; res.iterations < options.maxIterations; ++res.iterations) {
    Matrix6 damped = current.h;
    damped.diagonal() *= 1.0 + lambda;
    const Vector6 step = damped.ldlt().solve(-current.g);
    if (!step.allFinite()) break;
    const Eigen::Matrix3d rNew = expSo3(step.head<3>()) * r;
    const Eigen::Vector3d tNew = t + step.tail<3>();
    const Normal trial = accumulate(targetPoints, normalised, count, fx, fy, rNew, tNew, true);
    if (trial.valid && trial.cost <= current.cost) {
      r = rNew;
      t = tNew;
      current = trial;
      lambda = std::max(lambda * 0.1, 1e-12);
      if (step.norm() < options.stepTolerance) {
        res.converged = true;
        break;
      }
    } else {
      lambda *= 10;
      // No step lowers the cost any more: at the minimum, up to rounding. A refused step already
      // under the tolerance says so at once (more damping only shortens it).
      if (lambda > 1e12 || step.norm() < options.stepTolerance) {
        res.converged = true;
        break;
      }
    }
  }
  if (!r.allFinite() || !t.allFinite()) return false;
  // Re-orthonormalise: many small multiplicative updates drift off SO(3) by rounding.
  pose.orientation = Eigen::Quaterniond(r).normalized();
  pose.positionM = t;
  res.rmsPx = std::sqrt(current.cost / static_cast<double>(count));

  const std::size_t dof = 2 * count - 6;
  if (dof > 0) {
    // Condition test on the unit-free (correlation-scaled) matrix, since metres and radians differ.
    const Vector6 d = current.h.diagonal();
    if ((d.array() > 0).all()) {
      const Vector6 scale = d.cwiseSqrt().cwiseInverse();
      const Matrix6 unitFree = scale.asDiagonal() * current.h * scale.asDiagonal();
      const Eigen::SelfAdjointEigenSolver<Matrix6> eig(unitFree, Eigen::EigenvaluesOnly);
      if (eig.info() == Eigen::Success && eig.eigenvalues()(0) > 0 &&
          eig.eigenvalues()(0) / eig.eigenvalues()(5) >= kMinReciprocalCondition) {
        const double sigma2 = current.cost / static_cast<double>(dof);
        Matrix6 cov = scale.asDiagonal() * unitFree.inverse() * scale.asDiagonal() * sigma2;
        cov = (0.5 * (cov + cov.transpose())).eval();
        // Internal order is (rotation, translation); the published one is (translation, rotation).
        Matrix6 reordered;
        reordered.topLeftCorner<3, 3>() = cov.bottomRightCorner<3, 3>();
        reordered.topRightCorner<3, 3>() = cov.bottomLeftCorner<3, 3>();
        reordered.bottomLeftCorner<3, 3>() = cov.topRightCorner<3, 3>();
        reordered.bottomRightCorner<3, 3>() = cov.topLeftCorner<3, 3>();
        if (reordered.allFinite()) {
          for (int i = 0; i < 6; ++i) {
            for (int j = 0; j < 6; ++j)
              res.covariance[static_cast<std::size_t>(i * 6 + j)] = reordered(i, j);
          }
          res.covarianceValid = true;
        }
      }
    }
  }
  if (result) *result = res;
  return true;
}

}  // namespace edgetrack
