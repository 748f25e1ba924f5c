// SPDX-License-Identifier: Apache-2.0
// Per-target error-state filter on SE(3): world-frame poses from several cameras in, predictions
// out.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/pose.h"
#include "fusion/extrinsics.h"

namespace edgetrack {

using Matrix12d = Eigen::Matrix<double, 12, 12>;

/// One camera's pose of a target, already in the world frame (toWorld) and on the master's clock
/// (ClockSync::toMasterUtime).
struct WorldMeasurement {
  /// Microseconds of the master's clock: start of exposure of the frame.
  int64_t exposureUtime = 0;
  /// Takes target points into the world frame.
  Pose pose;
  /// Over (x, y, z) [m] and (rx, ry, rz) [rad] in the world frame, the convention of
  /// fusion/extrinsics.h. Must be positive definite: a pose without a covariance
  /// (lcmt_pose.covariance_valid false) needs one assigned by the caller.
  Matrix6d covariance = Matrix6d::Identity();
  /// Which camera saw it (for the caller's bookkeeping; the filter treats all alike).
  int32_t cameraId = 0;
};

struct PoseFilterOptions {
  /// Spectral density of the white acceleration driving the constant-velocity model, m^2/s^3.
  double accelerationNoise = 1.0;
  /// Same for the angular acceleration, rad^2/s^3.
  double angularAccelerationNoise = 10.0;
  /// One sigma of the velocity a new track starts with (at rest), m/s.
  double initialVelocitySigmaMps = 1.0;
  /// One sigma of the angular velocity a new track starts with (at rest), rad/s.
  double initialAngularVelocitySigmaRadps = 3.0;
  /// Mahalanobis distance squared above which a measurement is rejected. The default is the
  /// chi-square quantile for 6 degrees of freedom at 0.999: one good measurement in a thousand is
  /// rejected when the covariances are right.
  double gateChi2 = 22.458;
  /// Accepted measurements (the first included) before an acquired track is tracking.
  int acquireMeasurements = 3;
  /// Master-clock microseconds since the last accepted exposure after which the track is
  /// coasting (predicted only). Must exceed the exposure-to-arrival latency plus a frame period.
  int64_t coastAfterUs = 150'000;
  /// ... and after which it is lost: the next measurement starts a new track.
  int64_t lostAfterUs = 1'000'000;

  std::string validate() const;
};

/// Where a track is in its life, at a given master time.
enum class TrackStatus {
  kNone,      ///< no measurement yet
  kAcquired,  ///< started, fewer than acquireMeasurements accepted
  kTracking,  ///< measured recently
  kCoasting,  ///< no accepted measurement for coastAfterUs: prediction only, covariance growing
  kLost,      ///< none for lostAfterUs: the estimate is not to be used
};
const char* toString(TrackStatus status);

enum class MeasurementOutcome {
  kStarted,   ///< began a track (the first, or the first after the track was lost)
  kAccepted,  ///< passed the gate and updated the state
  kRejected,  ///< failed the Mahalanobis gate: an outlier (a flipped pose, a wrong association)
  kTooLate,   ///< older than every measurement in the history: cannot be placed, dropped
  kInvalid,   ///< non-finite, not a unit quaternion, or a covariance not positive definite
};

/// The filter's estimate after its latest measurement.
struct FilterState {
  bool started = false;
  /// Master microseconds the estimate is at (the last accepted exposure).
  int64_t timeUtime = 0;
  Eigen::Vector3d positionM = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocityMps = Eigen::Vector3d::Zero();
  /// Takes target axes into world axes.
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  /// World frame: d/dt R = [angularVelocity]x R.
  Eigen::Vector3d angularVelocityRadps = Eigen::Vector3d::Zero();
  /// Error covariance over (dp [m], dv [m/s], dtheta [rad], domega [rad/s]), all in the world
  /// frame; dtheta perturbs the orientation on the left: R_true = exp([dtheta]x) R.
  Matrix12d covariance = Matrix12d::Zero();
  int64_t lastAcceptedUtime = 0;
  int acceptedCount = 0;  // since the track started
};

/// What predict() returns: the pose at a master time, with the velocities and the covariance.
struct PosePrediction {
  TrackStatus status = TrackStatus::kNone;
  int64_t timeUtime = 0;
  Pose pose;
  Eigen::Vector3d velocityMps = Eigen::Vector3d::Zero();
  Eigen::Vector3d angularVelocityRadps = Eigen::Vector3d::Zero();
  /// 6x6 over (position, rotation vector), world frame, grown by the process noise up to
  /// timeUtime.
  Matrix6d covariance = Matrix6d::Zero();
};

/// One target's error-state Kalman filter on SE(3) with a constant-velocity model (position,
/// velocity, orientation quaternion, angular velocity; 12-state error covariance), fed with
/// world-frame measurements from any number of cameras.
///
/// A track starts from its first measurement as it is (at rest, with the measurement's
/// covariance): the gate needs a prior, so a flipped pose that starts a track is kept until the
/// track is lost; the acquired status marks that period.
///
/// Measurements may arrive out of order (cameras on different hosts, different latencies): the
/// filter keeps its last kHistory measurements with the state before each, and a late one is
/// put in its place by exposure time and the later ones re-run from there, which gives the same
/// state as if they had come in order. One older than the whole history is dropped (kTooLate).
/// Counters count each measurement's outcome once, when it arrives; a re-run may gate a later
/// measurement differently, and the state then follows the new decision.
///
/// Storage is fixed (about 55 KB); addMeasurement and predict never allocate. predict is const
/// and cheap, for a 1 kHz control loop. Not thread-safe: a fuser daemon serialises
/// addMeasurement and predict, or predicts from a copy of the state it publishes.
class PoseFilter {
 public:
  static constexpr int kHistory = 32;

  /// `options` must pass validate().
  explicit PoseFilter(const PoseFilterOptions& options = {});

  MeasurementOutcome addMeasurement(const WorldMeasurement& measurement);
  /// The pose at `masterUtime` (before or after the state's time), from the state by the motion
  /// model; the state is not changed.
  PosePrediction predict(int64_t masterUtime) const;
  TrackStatus status(int64_t masterUtime) const;
  const FilterState& state() const { return state_; }
  /// Forgets the track and the history; keeps the counters.
  void reset();

  int64_t startedCount() const { return started_; }
  int64_t acceptedCount() const { return accepted_; }
  int64_t rejectedCount() const { return rejected_; }
  int64_t tooLateCount() const { return tooLate_; }
  int64_t invalidCount() const { return invalid_; }
  /// Measurements that arrived after a later-exposed one and made the filter re-run.
  int64_t outOfSequenceCount() const { return outOfSequence_; }
  /// Mahalanobis distance squared of the latest arrived measurement (0 if it started a track).
  double lastMahalanobis2() const { return lastMahalanobis2_; }

 private:
  struct Entry {
    WorldMeasurement measurement;
    FilterState before;  // the state after every earlier entry, before this one
  };

  MeasurementOutcome apply(FilterState& s, const WorldMeasurement& m, double* mahalanobis2) const;
  void start(FilterState& s, const WorldMeasurement& m) const;
  Entry& entryAt(int i) { return history_[static_cast<std::size_t>((head_ + i) % kHistory)]; }
  void count(MeasurementOutcome outcome);

  PoseFilterOptions options_;
  FilterState state_;
  std::array<Entry, kHistory> history_{};
  int head_ = 0;
  int historyCount_ = 0;

  int64_t started_ = 0;
  int64_t accepted_ = 0;
  int64_t rejected_ = 0;
  int64_t tooLate_ = 0;
  int64_t invalid_ = 0;
  int64_t outOfSequence_ = 0;
  double lastMahalanobis2_ = 0;
};

/// What PoseFilter::predict and PoseFilter::status compute, from a copy of a filter's state and
/// the options it ran with: for a client that receives published states and predicts at its
/// own rate. Allocation-free.
PosePrediction predictFromState(const FilterState& state, const PoseFilterOptions& options,
                                int64_t masterUtime);
TrackStatus statusOf(const FilterState& state, const PoseFilterOptions& options,
                     int64_t masterUtime);
/// The whole state (and its 12x12 covariance) carried to `masterUtime` by the motion model, as
/// the filter does between measurements: for a fuser that publishes predicted states. The
/// lifecycle fields (lastAcceptedUtime, acceptedCount) stay. A state not started is returned as it
/// is. Allocation-free.
FilterState propagateState(const FilterState& state, const PoseFilterOptions& options,
                           int64_t masterUtime);

/// exp and log between rotation vectors (rad) and unit quaternions; log's angle is in [0, pi].
Eigen::Quaterniond quaternionFromRotationVector(const Eigen::Vector3d& v);
Eigen::Vector3d rotationVectorFromQuaternion(const Eigen::Quaterniond& q);

}  // namespace edgetrack
