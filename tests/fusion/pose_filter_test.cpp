// SPDX-License-Identifier: Apache-2.0
// Tests of fusion/pose_filter.h on synthetic trajectories with known truth, seen by two cameras.
#include "fusion/pose_filter.h"

#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "common/alloc_counter.h"
#include "fusion/extrinsics.h"

namespace edgetrack {
namespace {

constexpr int64_t kStartUtime = 7'000'000'000;  // master clock, arbitrary
constexpr int64_t kFramePeriodUs = 20'000;      // each camera at 50 Hz

double seconds(int64_t us) { return static_cast<double>(us) * 1e-6; }

// A camera at `position` looking along `forward` (world frame).
Extrinsics camera(int32_t id, const Eigen::Vector3d& position, const Eigen::Vector3d& forward) {
  const Eigen::Vector3d z = forward.normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r << x, y, z;
  Extrinsics e;
  e.cameraId = id;
  e.worldFromCamera.positionM = position;
  e.worldFromCamera.orientation = Eigen::Quaterniond(r);
  return e;
}

// Two cameras a metre from the origin, at right angles: one's depth is the other's lateral axis.
const Extrinsics kCameraA = camera(1, {-1, 0, 0.1}, {1, 0, -0.1});
const Extrinsics kCameraB = camera(2, {0, -1, 0.1}, {0, 1, -0.1});

// A tracker's noise in the camera frame: depth (z) ten times worse than across.
Matrix6d cameraNoise() {
  Matrix6d c = Matrix6d::Zero();
  c.diagonal() << 0.5e-3, 0.5e-3, 5e-3, 2e-3, 2e-3, 0.5e-3;
  return c.cwiseProduct(c);
}

using Trajectory = std::function<Pose(int64_t)>;

class Sensor {
 public:
  Sensor(const Extrinsics& e, uint64_t seed) : extrinsics_(e), rng_(seed) {}

  WorldMeasurement measure(const Pose& truthWorld, int64_t exposureUtime) {
    const Matrix6d c = cameraNoise();
    const Eigen::Isometry3d cameraFromTarget =
        extrinsics_.worldFromCamera.isometry().inverse() * truthWorld.isometry();
    Pose m = Pose::fromIsometry(cameraFromTarget);
    std::normal_distribution<double> n(0, 1);
    Eigen::Matrix<double, 6, 1> z;
    for (int i = 0; i < 6; ++i) z[i] = n(rng_);
    const Eigen::Matrix<double, 6, 1> d = Eigen::LLT<Matrix6d>(c).matrixL() * z;
    m.positionM += d.head<3>();
    m.orientation = quaternionFromRotationVector(d.tail<3>()) * m.orientation;
    const PoseWithCovariance w = toWorld(extrinsics_, m, c);
    WorldMeasurement out;
    out.exposureUtime = exposureUtime;
    out.pose = w.pose;
    out.covariance = w.covariance;
    out.cameraId = extrinsics_.cameraId;
    return out;
  }

 private:
  Extrinsics extrinsics_;
  std::mt19937_64 rng_;
};

// Measurements of camera A at kStartUtime + k * period, camera B half a period later, in
// exposure order.
std::vector<WorldMeasurement> measurements(const Trajectory& truth, double durationS, bool useA,
                                           bool useB, uint64_t seed) {
  Sensor a(kCameraA, seed);
  Sensor b(kCameraB, seed + 1000);
  std::vector<WorldMeasurement> out;
  for (int64_t t = kStartUtime; t < kStartUtime + static_cast<int64_t>(durationS * 1e6);
       t += kFramePeriodUs) {
    if (useA) out.push_back(a.measure(truth(t), t));
    if (useB) out.push_back(b.measure(truth(t + kFramePeriodUs / 2), t + kFramePeriodUs / 2));
  }
  return out;
}

Pose circling(int64_t t) {
  const double s = seconds(t - kStartUtime);
  Pose p;
  p.positionM = Eigen::Vector3d(0.1 * std::cos(s), 0.1 * std::sin(s), 0.02 * s);
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * s, Eigen::Vector3d::UnitZ())) *
                  Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  return p;
}

const Eigen::Vector3d kVelocity(0.2, -0.1, 0.05);
const Eigen::Vector3d kAngularVelocity(0.3, 0, 0.2);

Pose constantVelocity(int64_t t) {
  const double s = seconds(t - kStartUtime);
  Pose p;
  p.positionM = Eigen::Vector3d(0.05, 0.02, 0) + kVelocity * s;
  p.orientation = quaternionFromRotationVector(kAngularVelocity * s) *
                  Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  return p;
}

void expectSameState(const FilterState& a, const FilterState& b, double tolerance) {
  EXPECT_EQ(a.timeUtime, b.timeUtime);
  EXPECT_EQ(a.acceptedCount, b.acceptedCount);
  EXPECT_LE((a.positionM - b.positionM).norm(), tolerance);
  EXPECT_LE((a.velocityMps - b.velocityMps).norm(), tolerance);
  EXPECT_LE(rotationAngleBetween(a.orientation, b.orientation), tolerance);
  EXPECT_LE((a.angularVelocityRadps - b.angularVelocityRadps).norm(), tolerance);
  EXPECT_LE((a.covariance - b.covariance).cwiseAbs().maxCoeff(), tolerance);
}

TEST(PoseFilterTest, OptionsAreValidated) {
  EXPECT_TRUE(PoseFilterOptions{}.validate().empty());
  PoseFilterOptions o;
  o.lostAfterUs = o.coastAfterUs;
  EXPECT_NE(o.validate().find("lostAfterUs"), std::string::npos);
  o = {};
  o.gateChi2 = 0;
  EXPECT_NE(o.validate().find("gateChi2"), std::string::npos);
}

TEST(PoseFilterTest, RotationVectorRoundTrip) {
  const Eigen::Vector3d v(0.3, -2.0, 1.1);
  EXPECT_LT((rotationVectorFromQuaternion(quaternionFromRotationVector(v)) - v).norm(), 1e-12);
  // The two signs of a quaternion are one rotation.
  Eigen::Quaterniond q = quaternionFromRotationVector(v);
  q.coeffs() = -q.coeffs();
  EXPECT_LT((rotationVectorFromQuaternion(q) - v).norm(), 1e-12);
}

TEST(PoseFilterTest, StartsAcquiresTracksAndConvergesToTheMotion) {
  // The target truly moves at constant velocity: little process noise, tight convergence.
  PoseFilterOptions o;
  o.accelerationNoise = 1e-3;
  o.angularAccelerationNoise = 1e-3;
  PoseFilter dut(o);
  EXPECT_EQ(dut.status(kStartUtime), TrackStatus::kNone);
  const auto ms = measurements(constantVelocity, 4, true, false, 11);
  EXPECT_EQ(dut.addMeasurement(ms[0]), MeasurementOutcome::kStarted);
  EXPECT_EQ(dut.status(ms[0].exposureUtime), TrackStatus::kAcquired);
  EXPECT_EQ(dut.addMeasurement(ms[1]), MeasurementOutcome::kAccepted);
  EXPECT_EQ(dut.status(ms[1].exposureUtime), TrackStatus::kAcquired);
  EXPECT_EQ(dut.addMeasurement(ms[2]), MeasurementOutcome::kAccepted);
  EXPECT_EQ(dut.status(ms[2].exposureUtime), TrackStatus::kTracking);
  for (std::size_t i = 3; i < ms.size(); ++i) dut.addMeasurement(ms[i]);
  EXPECT_LE(dut.rejectedCount(), 1);  // the 0.999 gate on consistent covariances

  const FilterState& s = dut.state();
  const Pose truth = constantVelocity(s.timeUtime);
  EXPECT_LT((s.velocityMps - kVelocity).norm(), 0.02);
  EXPECT_LT((s.angularVelocityRadps - kAngularVelocity).norm(), 0.05);
  EXPECT_LT((s.positionM - truth.positionM).norm(), 3e-3);
  EXPECT_LT(rotationAngleBetween(s.orientation, truth.orientation), 3e-3);
  // At rest at the start, the velocity is wrong by all of kVelocity: the filter learnt it.
  EXPECT_GT(kVelocity.norm(), 0.2);
}

// RMS position and rotation errors of the filter after each update, from 1 s on.
struct Rms {
  double positionM = 0;
  double rotationRad = 0;
};
Rms filteredRms(const std::vector<WorldMeasurement>& ms, const Trajectory& truth) {
  PoseFilter dut;
  double sp = 0;
  double sr = 0;
  int n = 0;
  for (const WorldMeasurement& m : ms) {
    dut.addMeasurement(m);
    if (m.exposureUtime < kStartUtime + 1'000'000) continue;
    const Pose t = truth(m.exposureUtime);
    const PosePrediction p = dut.predict(m.exposureUtime);
    sp += (p.pose.positionM - t.positionM).squaredNorm();
    sr += std::pow(rotationAngleBetween(p.pose.orientation, t.orientation), 2);
    ++n;
  }
  return {std::sqrt(sp / n), std::sqrt(sr / n)};
}

std::string fmtTriple(double a, double b, double c) {
  return std::to_string(a) + " " + std::to_string(b) + " " + std::to_string(c);
}

TEST(PoseFilterTest, TwoCamerasFusedBeatEitherAlone) {
  const Rms a = filteredRms(measurements(circling, 8, true, false, 21), circling);
  const Rms b = filteredRms(measurements(circling, 8, false, true, 21), circling);
  const Rms both = filteredRms(measurements(circling, 8, true, true, 21), circling);
  ::testing::Test::RecordProperty(
      "rms_position_mm_a_b_both",
      fmtTriple(a.positionM * 1e3, b.positionM * 1e3, both.positionM * 1e3));
  ::testing::Test::RecordProperty(
      "rms_rotation_mrad_a_b_both",
      fmtTriple(a.rotationRad * 1e3, b.rotationRad * 1e3, both.rotationRad * 1e3));
  EXPECT_LT(both.positionM, 0.7 * std::min(a.positionM, b.positionM))
      << "A " << a.positionM << " B " << b.positionM << " both " << both.positionM;
  EXPECT_LT(both.rotationRad, std::min(a.rotationRad, b.rotationRad))
      << "A " << a.rotationRad << " B " << b.rotationRad << " both " << both.rotationRad;
}

// The covariance the filter reports is the size of its errors: on a truth drawn from the filter's
// own motion model (white accelerations of the configured density), the normalised estimation
// error squared of the 6-dof pose, between measurements, averages near 6, its dimension.
TEST(PoseFilterTest, ReportedCovarianceMatchesTheErrors) {
  PoseFilterOptions o;
  o.accelerationNoise = 0.01;
  o.angularAccelerationNoise = 0.01;
  constexpr double kDurationS = 8;
  constexpr int64_t kGridUs = 1000;
  std::vector<Pose> grid;
  {
    std::mt19937_64 rng(112);
    std::normal_distribution<double> n(0, 1);
    const double dt = seconds(kGridUs);
    Pose p;
    p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
    Eigen::Vector3d v(0.1, 0, 0);
    Eigen::Vector3d w(0, 0, 0.5);
    for (int64_t t = 0; t <= static_cast<int64_t>(kDurationS * 1e6) + 2 * kFramePeriodUs;
         t += kGridUs) {
      grid.push_back(p);
      p.positionM += v * dt;
      p.orientation = (quaternionFromRotationVector(w * dt) * p.orientation).normalized();
      v += std::sqrt(o.accelerationNoise * dt) * Eigen::Vector3d(n(rng), n(rng), n(rng));
      w += std::sqrt(o.angularAccelerationNoise * dt) * Eigen::Vector3d(n(rng), n(rng), n(rng));
    }
  }
  const Trajectory truth = [&](int64_t t) {
    return grid[static_cast<std::size_t>((t - kStartUtime) / kGridUs)];
  };
  const auto ms = measurements(truth, kDurationS, true, true, 111);
  PoseFilter dut(o);
  double sum = 0;
  int n = 0;
  for (const WorldMeasurement& m : ms) {
    dut.addMeasurement(m);
    if (m.exposureUtime < kStartUtime + 1'000'000) continue;
    const int64_t t = m.exposureUtime + 5000;
    const PosePrediction p = dut.predict(t);
    const Pose actual = truth(t);
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = actual.positionM - p.pose.positionM;
    e.tail<3>() = rotationVectorFromQuaternion(actual.orientation * p.pose.orientation.inverse());
    sum += e.dot(Eigen::LLT<Matrix6d>(p.covariance).solve(e));
    ++n;
  }
  const double nees = sum / n;
  ::testing::Test::RecordProperty("mean_nees", std::to_string(nees));
  EXPECT_GT(nees, 4);
  EXPECT_LT(nees, 9);
}

TEST(PoseFilterTest, GateRejectsAFlipAndAFiveCentimetreOutlierAndCountsThem) {
  const auto ms = measurements(constantVelocity, 2, true, true, 31);
  PoseFilter dut;
  PoseFilter reference;
  for (std::size_t i = 0; i < ms.size(); ++i) {
    dut.addMeasurement(ms[i]);
    reference.addMeasurement(ms[i]);
  }
  const int64_t t = ms.back().exposureUtime + kFramePeriodUs / 2;
  Sensor a(kCameraA, 32);
  const WorldMeasurement good = a.measure(constantVelocity(t), t);

  WorldMeasurement flipped = good;  // the planar ambiguity's worst case: half a turn
  flipped.pose.orientation =
      flipped.pose.orientation *
      Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()));
  EXPECT_EQ(dut.addMeasurement(flipped), MeasurementOutcome::kRejected);
  EXPECT_GT(dut.lastMahalanobis2(), 22.458);
  EXPECT_EQ(dut.rejectedCount(), reference.rejectedCount() + 1);

  WorldMeasurement shifted = good;
  shifted.exposureUtime += 1000;
  shifted.pose.positionM += Eigen::Vector3d(0, 0.05, 0);  // across camera A: 100 sigma
  EXPECT_EQ(dut.addMeasurement(shifted), MeasurementOutcome::kRejected);
  EXPECT_EQ(dut.rejectedCount(), reference.rejectedCount() + 2);
  expectSameState(dut.state(), reference.state(), 0);

  // The good one at the same time is accepted: the gate is not simply closed.
  WorldMeasurement later = a.measure(constantVelocity(t + 2000), t + 2000);
  EXPECT_EQ(dut.addMeasurement(later), MeasurementOutcome::kAccepted);
  EXPECT_LT(dut.lastMahalanobis2(), 22.458);
}

TEST(PoseFilterTest, OutOfOrderMeasurementGivesTheSameStateAsInOrder) {
  const auto ms = measurements(circling, 0.8, true, true, 41);  // 80 measurements
  ASSERT_GT(ms.size(), static_cast<std::size_t>(PoseFilter::kHistory) + 10);
  PoseFilter inOrder;
  for (const auto& m : ms) inOrder.addMeasurement(m);

  // Camera B's measurement arrives after A's and B's next four (a slower host).
  const std::size_t lateIndex = ms.size() - 5;
  ASSERT_EQ(ms[lateIndex].cameraId, kCameraB.cameraId);
  std::vector<WorldMeasurement> arrival = ms;
  const WorldMeasurement late = arrival[lateIndex];
  arrival.erase(arrival.begin() + static_cast<std::ptrdiff_t>(lateIndex));
  arrival.insert(arrival.begin() + static_cast<std::ptrdiff_t>(lateIndex + 4), late);
  PoseFilter dut;
  for (const auto& m : arrival) dut.addMeasurement(m);
  EXPECT_EQ(dut.outOfSequenceCount(), 1);
  expectSameState(dut.state(), inOrder.state(), 1e-12);
  EXPECT_EQ(dut.acceptedCount(), inOrder.acceptedCount());

  // Simply dropping it gives a different state: the comparison can tell.
  PoseFilter dropped;
  for (std::size_t i = 0; i < ms.size(); ++i)
    if (i != lateIndex) dropped.addMeasurement(ms[i]);
  EXPECT_GT((dropped.state().positionM - inOrder.state().positionM).norm(), 1e-6);
}

TEST(PoseFilterTest, MeasurementOlderThanTheHistoryIsTooLate) {
  const auto ms = measurements(circling, 1, true, false, 51);
  PoseFilter dut;
  for (std::size_t i = 1; i < ms.size(); ++i) dut.addMeasurement(ms[i]);
  const FilterState before = dut.state();
  EXPECT_EQ(dut.addMeasurement(ms[0]), MeasurementOutcome::kTooLate);
  EXPECT_EQ(dut.tooLateCount(), 1);
  expectSameState(dut.state(), before, 0);
}

TEST(PoseFilterTest, CoastsThenIsLostThenRestarts) {
  PoseFilterOptions o;
  o.coastAfterUs = 150'000;
  o.lostAfterUs = 1'000'000;
  PoseFilter dut(o);
  const auto ms = measurements(constantVelocity, 1, true, true, 61);
  for (const auto& m : ms) dut.addMeasurement(m);
  const int64_t last = ms.back().exposureUtime;
  EXPECT_EQ(dut.status(last + 100'000), TrackStatus::kTracking);
  EXPECT_EQ(dut.status(last + 200'000), TrackStatus::kCoasting);
  EXPECT_EQ(dut.status(last + 900'000), TrackStatus::kCoasting);
  EXPECT_EQ(dut.status(last + 1'100'000), TrackStatus::kLost);
  EXPECT_EQ(dut.predict(last + 1'100'000).status, TrackStatus::kLost);

  // While coasting the covariance only grows.
  double previous = 0;
  for (const int64_t dt : {0, 50'000, 200'000, 500'000, 1'000'000}) {
    const double trace = dut.predict(last + dt).covariance.trace();
    EXPECT_GT(trace, previous) << dt;
    previous = trace;
  }

  Sensor a(kCameraA, 62);
  const int64_t back = last + 1'500'000;
  EXPECT_EQ(dut.addMeasurement(a.measure(constantVelocity(back), back)),
            MeasurementOutcome::kStarted);
  EXPECT_EQ(dut.startedCount(), 2);
  EXPECT_EQ(dut.status(back), TrackStatus::kAcquired);
}

// A 1 kHz loop asks for the pose now; measurements arrive 40 ms after their exposure. Holding the
// newest measurement lags a target moving at 0.5 m/s by tens of millimetres; the prediction
// does not.
TEST(PoseFilterTest, PredictionAtOneKilohertzRemovesTheLatencyBias) {
  const Eigen::Vector3d velocity(0.5, 0, 0);
  const Trajectory moving = [&](int64_t t) {
    Pose p;
    p.positionM = Eigen::Vector3d(-0.5, 0, 0) + velocity * seconds(t - kStartUtime);
    return p;
  };
  const auto ms = measurements(moving, 2.2, true, true, 71);
  constexpr int64_t kLatencyUs = 40'000;
  PoseFilter dut;
  std::size_t next = 0;
  const WorldMeasurement* held = nullptr;
  double holdBias = 0;
  double predictBias = 0;
  double holdSquares = 0;
  double predictSquares = 0;
  int n = 0;
  for (int64_t now = kStartUtime; now < kStartUtime + 2'000'000; now += 1000) {
    while (next < ms.size() && ms[next].exposureUtime + kLatencyUs <= now) {
      dut.addMeasurement(ms[next]);
      held = &ms[next];
      ++next;
    }
    if (now < kStartUtime + 500'000 || held == nullptr) continue;
    const Eigen::Vector3d truth = moving(now).positionM;
    const Eigen::Vector3d hold = held->pose.positionM - truth;
    const Eigen::Vector3d predicted = dut.predict(now).pose.positionM - truth;
    holdBias += hold.dot(velocity.normalized());
    predictBias += predicted.dot(velocity.normalized());
    holdSquares += hold.squaredNorm();
    predictSquares += predicted.squaredNorm();
    ++n;
  }
  holdBias /= n;
  predictBias /= n;
  ::testing::Test::RecordProperty(
      "bias_mm_hold_predict_rms_mm_hold_predict",
      fmtTriple(holdBias * 1e3, predictBias * 1e3, std::sqrt(holdSquares / n) * 1e3) + " " +
          std::to_string(std::sqrt(predictSquares / n) * 1e3));
  EXPECT_LT(holdBias, -0.015) << "holding lags by latency plus half a frame";
  EXPECT_LT(std::abs(predictBias), 0.1 * std::abs(holdBias));
  EXPECT_LT(std::sqrt(predictSquares / n), 0.2 * std::sqrt(holdSquares / n));
}

TEST(PoseFilterTest, PredictChangesNothingAndNothingAllocates) {
  const auto ms = measurements(circling, 1, true, true, 81);
  std::vector<WorldMeasurement> arrival = ms;
  std::swap(arrival[70], arrival[72]);  // one re-run on the way
  PoseFilter dut;
  PoseFilter reference;
  AllocationCounter::start();
  double sum = 0;
  for (const auto& m : arrival) {
    dut.addMeasurement(m);
    for (int k = 0; k < 20; ++k) sum += dut.predict(m.exposureUtime + k * 1000).pose.positionM.x();
  }
  EXPECT_EQ(AllocationCounter::stop(), 0);
  EXPECT_NE(sum, 0);
  for (const auto& m : arrival) reference.addMeasurement(m);
  expectSameState(dut.state(), reference.state(), 0);
  EXPECT_EQ(dut.outOfSequenceCount(), 2);
}

TEST(PoseFilterTest, PredictAtTheStateTimeIsTheState) {
  const auto ms = measurements(circling, 0.5, true, true, 91);
  PoseFilter dut;
  for (const auto& m : ms) dut.addMeasurement(m);
  const FilterState& s = dut.state();
  const PosePrediction p = dut.predict(s.timeUtime);
  EXPECT_EQ(p.pose.positionM, s.positionM);
  EXPECT_LT(rotationAngleBetween(p.pose.orientation, s.orientation), 1e-12);
  EXPECT_LT((p.covariance.topLeftCorner<3, 3>() - s.covariance.topLeftCorner<3, 3>()).norm(),
            1e-18);
  EXPECT_LT((p.covariance.bottomRightCorner<3, 3>() - s.covariance.block<3, 3>(6, 6)).norm(),
            1e-18);
  // A client holding a copy of the state predicts the same.
  const int64_t later = s.timeUtime + 30'000;
  const PosePrediction copy = predictFromState(FilterState(s), PoseFilterOptions{}, later);
  EXPECT_EQ(copy.pose.positionM, dut.predict(later).pose.positionM);
  EXPECT_EQ(copy.covariance, dut.predict(later).covariance);
  EXPECT_EQ(copy.status, TrackStatus::kTracking);
  EXPECT_NE(copy.pose.positionM, p.pose.positionM);
}

TEST(PoseFilterTest, PropagatedStatePredictsWhatTheStateDoes) {
  const auto ms = measurements(circling, 0.5, true, true, 95);
  PoseFilter dut;
  for (const auto& m : ms) dut.addMeasurement(m);
  const FilterState& s = dut.state();
  const int64_t later = s.timeUtime + 40'000;
  const FilterState moved = propagateState(s, PoseFilterOptions{}, later);
  EXPECT_EQ(moved.timeUtime, later);
  EXPECT_EQ(moved.lastAcceptedUtime, s.lastAcceptedUtime);
  EXPECT_EQ(moved.acceptedCount, s.acceptedCount);
  // Its pose and pose covariance are the prediction's, and predicting from it at its own time
  // gives it back.
  const PosePrediction p = dut.predict(later);
  EXPECT_LT((moved.positionM - p.pose.positionM).norm(), 1e-12);
  EXPECT_LT(rotationAngleBetween(moved.orientation, p.pose.orientation), 1e-12);
  EXPECT_LT((moved.covariance.topLeftCorner<3, 3>() - p.covariance.topLeftCorner<3, 3>()).norm(),
            1e-15);
  EXPECT_LT((moved.covariance.block<3, 3>(6, 6) - p.covariance.bottomRightCorner<3, 3>()).norm(),
            1e-15);
  // The velocity blocks grew too (the filter's own propagation, not only the pose rows).
  EXPECT_GT(moved.covariance(3, 3), s.covariance(3, 3));
  EXPECT_FALSE(propagateState(FilterState{}, PoseFilterOptions{}, later).started);
}

TEST(PoseFilterTest, InvalidMeasurementsAreRefusedAndCounted) {
  const auto ms = measurements(circling, 0.2, true, false, 101);
  PoseFilter dut;
  for (const auto& m : ms) dut.addMeasurement(m);
  const FilterState before = dut.state();
  WorldMeasurement nan = ms.back();
  nan.exposureUtime += 1000;
  nan.pose.positionM.x() = std::nan("");
  EXPECT_EQ(dut.addMeasurement(nan), MeasurementOutcome::kInvalid);
  WorldMeasurement singular = ms.back();
  singular.exposureUtime += 2000;
  singular.covariance.setZero();  // "unknown", not "exact"
  EXPECT_EQ(dut.addMeasurement(singular), MeasurementOutcome::kInvalid);
  EXPECT_EQ(dut.invalidCount(), 2);
  expectSameState(dut.state(), before, 0);
}

}  // namespace
}  // namespace edgetrack
