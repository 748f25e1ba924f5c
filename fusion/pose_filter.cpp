// SPDX-License-Identifier: Apache-2.0
// Per-target error-state filter on SE(3): world-frame poses from several cameras in, predictions
// out.
#include "fusion/pose_filter.h"

#include <cmath>

#include <fmt/format.h>
#include <Eigen/Cholesky>

namespace edgetrack {
namespace {

// Error-state blocks: position, velocity, orientation, angular velocity.
constexpr int kP = 0;
constexpr int kV = 3;
constexpr int kTheta = 6;
constexpr int kOmega = 9;

using Matrix6x12d = Eigen::Matrix<double, 6, 12>;
using Matrix12x6d = Eigen::Matrix<double, 12, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Vector12d = Eigen::Matrix<double, 12, 1>;

double seconds(int64_t us) { return static_cast<double>(us) * 1e-6; }

// Discrete white-noise-acceleration covariance of one (value, rate) pair over dt, per axis.
void addProcessNoise(Matrix12d& p, int value, int rate, double density, double dt) {
  const double a = std::abs(dt);
  const Eigen::Matrix3d i = Eigen::Matrix3d::Identity();
  p.block<3, 3>(value, value) += density * a * a * a / 3 * i;
  p.block<3, 3>(value, rate) += density * a * a / 2 * i;
  p.block<3, 3>(rate, value) += density * a * a / 2 * i;
  p.block<3, 3>(rate, rate) += density * a * i;
}

// The state's propagation Jacobian over dt: dp += dv dt; dtheta -> exp(omega dt) dtheta +
// domega dt (a left perturbation carried through the rotation of the interval).
Matrix12d transition(const Eigen::Matrix3d& rotationOverDt, double dt) {
  Matrix12d f = Matrix12d::Identity();
  f.block<3, 3>(kP, kV) = dt * Eigen::Matrix3d::Identity();
  f.block<3, 3>(kTheta, kTheta) = rotationOverDt;
  f.block<3, 3>(kTheta, kOmega) = dt * Eigen::Matrix3d::Identity();
  return f;
}

void propagate(FilterState& s, int64_t toUtime, const PoseFilterOptions& o) {
  const double dt = seconds(toUtime - s.timeUtime);
  const Eigen::Quaterniond dq = quaternionFromRotationVector(s.angularVelocityRadps * dt);
  s.positionM += s.velocityMps * dt;
  s.orientation = (dq * s.orientation).normalized();
  const Matrix12d f = transition(dq.toRotationMatrix(), dt);
  s.covariance = (f * s.covariance * f.transpose()).eval();
  addProcessNoise(s.covariance, kP, kV, o.accelerationNoise, dt);
  addProcessNoise(s.covariance, kTheta, kOmega, o.angularAccelerationNoise, dt);
  s.timeUtime = toUtime;
}

bool usable(const WorldMeasurement& m) {
  if (!m.pose.positionM.allFinite() || !m.pose.orientation.coeffs().allFinite()) return false;
  if (std::abs(m.pose.orientation.norm() - 1) > 1e-3) return false;
  if (!m.covariance.allFinite()) return false;
  if ((m.covariance - m.covariance.transpose()).cwiseAbs().maxCoeff() >
      1e-9 * m.covariance.cwiseAbs().maxCoeff())
    return false;
  const Eigen::LLT<Matrix6d> llt(m.covariance);
  return llt.info() == Eigen::Success;
}

}  // namespace

Eigen::Quaterniond quaternionFromRotationVector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-9) return Eigen::Quaterniond(1, v.x() / 2, v.y() / 2, v.z() / 2).normalized();
  const Eigen::Vector3d axis = v / angle;
  const double s = std::sin(angle / 2);
  return {std::cos(angle / 2), axis.x() * s, axis.y() * s, axis.z() * s};
}

Eigen::Vector3d rotationVectorFromQuaternion(const Eigen::Quaterniond& qIn) {
  Eigen::Quaterniond q = qIn.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double n = q.vec().norm();
  if (n < 1e-12) return 2 * q.vec() / q.w();
  return q.vec() * (2 * std::atan2(n, q.w()) / n);
}

const char* toString(TrackStatus status) {
  switch (status) {
    case TrackStatus::kNone:
      return "none";
    case TrackStatus::kAcquired:
      return "acquired";
    case TrackStatus::kTracking:
      return "tracking";
    case TrackStatus::kCoasting:
      return "coasting";
    case TrackStatus::kLost:
      return "lost";
  }
  return "?";
}

std::string PoseFilterOptions::validate() const {
  if (!(accelerationNoise > 0)) return "accelerationNoise must be > 0";
  if (!(angularAccelerationNoise > 0)) return "angularAccelerationNoise must be > 0";
  if (!(initialVelocitySigmaMps > 0)) return "initialVelocitySigmaMps must be > 0";
  if (!(initialAngularVelocitySigmaRadps > 0))
    return "initialAngularVelocitySigmaRadps must be > 0";
  if (!(gateChi2 > 0)) return "gateChi2 must be > 0";
  if (acquireMeasurements < 1) return "acquireMeasurements must be >= 1";
  if (coastAfterUs <= 0) return "coastAfterUs must be > 0";
  if (lostAfterUs <= coastAfterUs) return "lostAfterUs must be > coastAfterUs";
  return {};
}

PoseFilter::PoseFilter(const PoseFilterOptions& options) : options_(options) {}

void PoseFilter::reset() {
  state_ = FilterState{};
  head_ = 0;
  historyCount_ = 0;
}

void PoseFilter::start(FilterState& s, const WorldMeasurement& m) const {
  s = FilterState{};
  s.started = true;
  s.timeUtime = m.exposureUtime;
  s.positionM = m.pose.positionM;
  s.orientation = m.pose.orientation.normalized();
  const Eigen::Matrix3d i = Eigen::Matrix3d::Identity();
  s.covariance.block<3, 3>(kP, kP) = m.covariance.block<3, 3>(0, 0);
  s.covariance.block<3, 3>(kP, kTheta) = m.covariance.block<3, 3>(0, 3);
  s.covariance.block<3, 3>(kTheta, kP) = m.covariance.block<3, 3>(3, 0);
  s.covariance.block<3, 3>(kTheta, kTheta) = m.covariance.block<3, 3>(3, 3);
  s.covariance.block<3, 3>(kV, kV) =
      options_.initialVelocitySigmaMps * options_.initialVelocitySigmaMps * i;
  s.covariance.block<3, 3>(kOmega, kOmega) =
      options_.initialAngularVelocitySigmaRadps * options_.initialAngularVelocitySigmaRadps * i;
  s.lastAcceptedUtime = m.exposureUtime;
  s.acceptedCount = 1;
}

MeasurementOutcome PoseFilter::apply(FilterState& s, const WorldMeasurement& m,
                                     double* mahalanobis2) const {
  *mahalanobis2 = 0;
  if (!s.started || m.exposureUtime - s.lastAcceptedUtime > options_.lostAfterUs) {
    start(s, m);
    return MeasurementOutcome::kStarted;
  }
  // Gate on the prior propagated to the exposure; keep the state untouched if rejected.
  FilterState prior = s;
  propagate(prior, m.exposureUtime, options_);

  Vector6d r;
  r.head<3>() = m.pose.positionM - prior.positionM;
  r.tail<3>() = rotationVectorFromQuaternion(m.pose.orientation * prior.orientation.inverse());

  // H selects position and orientation: P H^T is those columns of P, H P H^T those blocks.
  Matrix12x6d pht;
  pht.leftCols<3>() = prior.covariance.middleCols<3>(kP);
  pht.rightCols<3>() = prior.covariance.middleCols<3>(kTheta);
  Matrix6d innovation;
  innovation.topRows<3>() = pht.middleRows<3>(kP);
  innovation.bottomRows<3>() = pht.middleRows<3>(kTheta);
  innovation += m.covariance;
  const Eigen::LLT<Matrix6d> llt(innovation);
  if (llt.info() != Eigen::Success) return MeasurementOutcome::kRejected;
  const Vector6d whitened = llt.matrixL().solve(r);
  *mahalanobis2 = whitened.squaredNorm();
  if (!(*mahalanobis2 <= options_.gateChi2)) return MeasurementOutcome::kRejected;

  // K = P H^T S^-1; Joseph form keeps the covariance symmetric positive definite.
  const Matrix12x6d gain = llt.solve(pht.transpose()).transpose();
  const Vector12d dx = gain * r;
  Eigen::Matrix<double, 6, 12> h = Eigen::Matrix<double, 6, 12>::Zero();
  h.block<3, 3>(0, kP).setIdentity();
  h.block<3, 3>(3, kTheta).setIdentity();
  const Matrix12d ikh = Matrix12d::Identity() - gain * h;
  prior.covariance =
      ikh * prior.covariance * ikh.transpose() + gain * m.covariance * gain.transpose();
  prior.covariance = 0.5 * (prior.covariance + prior.covariance.transpose()).eval();

  prior.positionM += dx.segment<3>(kP);
  prior.velocityMps += dx.segment<3>(kV);
  prior.orientation =
      (quaternionFromRotationVector(dx.segment<3>(kTheta)) * prior.orientation).normalized();
  prior.angularVelocityRadps += dx.segment<3>(kOmega);
  prior.lastAcceptedUtime = m.exposureUtime;
  ++prior.acceptedCount;
  s = prior;
  return MeasurementOutcome::kAccepted;
}

void PoseFilter::count(MeasurementOutcome outcome) {
  switch (outcome) {
    case MeasurementOutcome::kStarted:
      ++started_;
      break;
    case MeasurementOutcome::kAccepted:
      ++accepted_;
      break;
    case MeasurementOutcome::kRejected:
      ++rejected_;
      break;
    case MeasurementOutcome::kTooLate:
      ++tooLate_;
      break;
    case MeasurementOutcome::kInvalid:
      ++invalid_;
      break;
  }
}

MeasurementOutcome PoseFilter::addMeasurement(const WorldMeasurement& measurement) {
  if (!usable(measurement)) {
    count(MeasurementOutcome::kInvalid);
    return MeasurementOutcome::kInvalid;
  }
  const int64_t t = measurement.exposureUtime;
  if (historyCount_ == 0 || t >= entryAt(historyCount_ - 1).measurement.exposureUtime) {
    if (historyCount_ == kHistory) {
      head_ = (head_ + 1) % kHistory;
      --historyCount_;
    }
    Entry& e = entryAt(historyCount_++);
    e.measurement = measurement;
    e.before = state_;
    const MeasurementOutcome outcome = apply(state_, measurement, &lastMahalanobis2_);
    count(outcome);
    return outcome;
  }

  if (t < entryAt(0).measurement.exposureUtime) {
    count(MeasurementOutcome::kTooLate);
    return MeasurementOutcome::kTooLate;
  }
  ++outOfSequence_;
  // The first entry exposed after it: the late one goes before it, from the state it saw.
  int j = 0;
  while (entryAt(j).measurement.exposureUtime <= t) ++j;
  FilterState s = entryAt(j).before;
  if (historyCount_ == kHistory) {
    head_ = (head_ + 1) % kHistory;
    --historyCount_;
    --j;
  }
  for (int k = historyCount_; k > j; --k) entryAt(k) = entryAt(k - 1);
  ++historyCount_;
  entryAt(j).measurement = measurement;

  MeasurementOutcome outcome = MeasurementOutcome::kAccepted;
  for (int k = j; k < historyCount_; ++k) {
    Entry& e = entryAt(k);
    e.before = s;
    double m2 = 0;
    const MeasurementOutcome o = apply(s, e.measurement, &m2);
    if (k == j) {
      outcome = o;
      lastMahalanobis2_ = m2;
    }
  }
  state_ = s;
  count(outcome);
  return outcome;
}

TrackStatus statusOf(const FilterState& state, const PoseFilterOptions& options,
                     int64_t masterUtime) {
  if (!state.started) return TrackStatus::kNone;
  const int64_t since = masterUtime - state.lastAcceptedUtime;
  if (since > options.lostAfterUs) return TrackStatus::kLost;
  if (since > options.coastAfterUs) return TrackStatus::kCoasting;
  if (state.acceptedCount < options.acquireMeasurements) return TrackStatus::kAcquired;
  return TrackStatus::kTracking;
}

PosePrediction predictFromState(const FilterState& state, const PoseFilterOptions& options,
                                int64_t masterUtime) {
  PosePrediction out;
  out.status = statusOf(state, options, masterUtime);
  out.timeUtime = masterUtime;
  if (!state.started) return out;
  const FilterState& s = state;
  const double dt = seconds(masterUtime - s.timeUtime);
  const Eigen::Quaterniond dq = quaternionFromRotationVector(s.angularVelocityRadps * dt);
  out.pose.positionM = s.positionM + s.velocityMps * dt;
  out.pose.orientation = (dq * s.orientation).normalized();
  out.velocityMps = s.velocityMps;
  out.angularVelocityRadps = s.angularVelocityRadps;

  // Only the pose rows of the transition: A = H F, covariance A P A^T + H Q H^T.
  Matrix6x12d a = Matrix6x12d::Zero();
  a.block<3, 3>(0, kP).setIdentity();
  a.block<3, 3>(0, kV) = dt * Eigen::Matrix3d::Identity();
  a.block<3, 3>(3, kTheta) = dq.toRotationMatrix();
  a.block<3, 3>(3, kOmega) = dt * Eigen::Matrix3d::Identity();
  out.covariance = a * s.covariance * a.transpose();
  const double cube = std::abs(dt * dt * dt) / 3;
  out.covariance.topLeftCorner<3, 3>().diagonal().array() += options.accelerationNoise * cube;
  out.covariance.bottomRightCorner<3, 3>().diagonal().array() +=
      options.angularAccelerationNoise * cube;
  return out;
}

FilterState propagateState(const FilterState& state, const PoseFilterOptions& options,
                           int64_t masterUtime) {
  FilterState out = state;
  if (out.started) propagate(out, masterUtime, options);
  return out;
}

TrackStatus PoseFilter::status(int64_t masterUtime) const {
  return statusOf(state_, options_, masterUtime);
}

PosePrediction PoseFilter::predict(int64_t masterUtime) const {
  return predictFromState(state_, options_, masterUtime);
}

}  // namespace edgetrack
