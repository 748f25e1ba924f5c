// SPDX-License-Identifier: Apache-2.0
// Tests of the sweep reports: per-sample errors, flips, the summary per point, target checks.
#include "testbed/sweep_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace edgetrack::testbed {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Sample sampleAt(uint32_t index, SweepAxis axis, double value) {
  Sample s;
  s.index = index;
  s.varied = axis;
  s.value = value;
  s.truth.positionM = Eigen::Vector3d(0.01, -0.02, 0.3);
  s.truth.orientation = orientationFromRollPitchYaw({0.3, 0.2, -0.1});
  return s;
}

SampleResult resultOf(const Sample& s, const Eigen::Vector3d& dp, const Eigen::Quaterniond& dq) {
  SampleResult r;
  r.index = s.index;
  r.status = SampleStatus::kFound;
  const Eigen::Vector3d p = s.truth.positionM + dp;
  const Eigen::Quaterniond q = (dq * s.truth.orientation).normalized();
  for (int i = 0; i < 3; ++i) r.positionM[i] = p[i];
  r.orientationWxyz[0] = q.w();
  r.orientationWxyz[1] = q.x();
  r.orientationWxyz[2] = q.y();
  r.orientationWxyz[3] = q.z();
  return r;
}

TEST(SweepReportTest, ErrorsAreEstimateMinusTruthPerAxis) {
  const Sample s = sampleAt(0, SweepAxis::kPitch, 10);
  const auto e = sampleError(
      s, resultOf(s, {0.0001, -0.0002, 0.0003},
                  Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * kDeg, Eigen::Vector3d::UnitX()))));
  EXPECT_NEAR(e.xMm, 0.1, 1e-9);
  EXPECT_NEAR(e.yMm, -0.2, 1e-9);
  EXPECT_NEAR(e.zMm, 0.3, 1e-9);
  EXPECT_NEAR(e.pitchDeg, 0.5, 1e-9);
  EXPECT_NEAR(e.rollDeg, 0, 1e-9);
  EXPECT_NEAR(e.yawDeg, 0, 1e-9);
  EXPECT_NEAR(e.angleDeg, 0.5, 1e-9);
  EXPECT_FALSE(e.flipped);
}

TEST(SweepReportTest, PositionErrorSplitsAlongAndAcrossTheLineOfSight) {
  const Sample s = sampleAt(0, SweepAxis::kDistance, 0.3);
  const Eigen::Vector3d sight = s.truth.positionM.normalized();
  const Eigen::Vector3d across = sight.cross(Eigen::Vector3d::UnitX()).normalized();
  // 1 mm nearer than the truth along the line of sight, 0.5 mm across it.
  const Eigen::Vector3d d = -0.001 * sight + 0.0005 * across;
  const auto e = sampleError(s, resultOf(s, d, Eigen::Quaterniond::Identity()));
  EXPECT_NEAR(e.rangeMm, -1.0, 1e-9);
  EXPECT_NEAR(e.lateralMm, 0.5, 1e-9);
  EXPECT_NEAR(e.xMm, d.x() * 1e3, 1e-9);
  EXPECT_NEAR(std::hypot(e.rangeMm, e.lateralMm), e.positionMm, 1e-9);
  // Per point: the RMS of each, and the range's mean shows in its spread (here a bias only).
  const std::vector<Sample> samples = {s, sampleAt(1, SweepAxis::kDistance, 0.3)};
  const std::vector<SampleResult> results = {
      resultOf(samples[0], d, Eigen::Quaterniond::Identity()),
      resultOf(samples[1], d, Eigen::Quaterniond::Identity())};
  const auto points = summarise(samples, results);
  ASSERT_EQ(points.size(), 1u);
  EXPECT_NEAR(points[0].rms[8], 1.0, 1e-9);
  EXPECT_NEAR(points[0].stddev[8], 0.0, 1e-6);
  EXPECT_NEAR(points[0].max[8], 1.0, 1e-9);
  EXPECT_NEAR(points[0].rms[9], 0.5, 1e-9);
}

TEST(SweepReportTest, ErrorIsWeighedByThePublishedCovariance) {
  const Sample s = sampleAt(0, SweepAxis::kDistance, 0.3);
  // 2 sigma off in x (sigma 0.1 mm) and 1 sigma in rotation about z (sigma 0.01 rad).
  SampleResult r = resultOf(s, {0.0002, 0, 0},
                            Eigen::Quaterniond(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitZ())));
  EXPECT_TRUE(std::isnan(sampleError(s, r).neesPosition));  // no covariance, no figure
  r.covarianceValid = true;
  for (int i = 0; i < 3; ++i) r.covariance[i * 7] = 1e-8;  // (0.1 mm)^2
  for (int i = 3; i < 6; ++i) r.covariance[i * 7] = 1e-4;  // (0.01 rad)^2
  r.covariance[1] = r.covariance[6] = 0.5e-8;              // x, y correlated
  const auto e = sampleError(s, r);
  // With x and y correlated (rho 0.5), an error in x alone weighs 4 / (1 - 0.25).
  EXPECT_NEAR(e.neesPosition, 4.0 / 0.75, 1e-6);
  EXPECT_NEAR(e.neesOrientation, 1.0, 1e-6);
  const std::vector<Sample> samples = {s};
  const auto points = summarise(samples, {r});
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0].withCovariance, 1);
  EXPECT_NEAR(points[0].meanNeesPosition, 4.0 / 0.75, 1e-6);
  EXPECT_EQ(points[0].within95Position, 1);  // 5.3 < 7.81
  EXPECT_EQ(points[0].within95Orientation, 1);
  EXPECT_NE(formatCovarianceCheck(points).find("5.33"), std::string::npos)
      << formatCovarianceCheck(points);
  // 3 sigma alone in x is outside the 95 % ellipsoid of three dimensions.
  r.covariance[1] = r.covariance[6] = 0;
  r.positionM[0] = s.truth.positionM.x() + 0.0003;
  const auto outside = summarise(samples, {r});
  EXPECT_NEAR(outside[0].meanNeesPosition, 9.0, 1e-6);
  EXPECT_EQ(outside[0].within95Position, 0);
}

TEST(SweepReportTest, ErrorIsSetAgainstTheBoundOverTheSameSamples) {
  // Two samples with a bound of 0.1 mm (x), 0.2 mm (z), one without; errors 0.3 and 0.1 mm in
  // x: the point's RMS over the bounded ones is sqrt((0.09 + 0.01) / 2), the bound 0.1.
  std::vector<Sample> s = {sampleAt(0, SweepAxis::kDistance, 0.3),
                           sampleAt(1, SweepAxis::kDistance, 0.3),
                           sampleAt(2, SweepAxis::kDistance, 0.3)};
  std::vector<SampleResult> r = {resultOf(s[0], {0.0003, 0, 0}, Eigen::Quaterniond::Identity()),
                                 resultOf(s[1], {-0.0001, 0, 0}, Eigen::Quaterniond::Identity()),
                                 resultOf(s[2], {0.005, 0, 0}, Eigen::Quaterniond::Identity())};
  for (int k = 0; k < 2; ++k) {
    r[k].boundValid = true;
    r[k].positionBound[0] = 1e-8;
    r[k].positionBound[4] = 1e-8;
    r[k].positionBound[8] = 4e-8;
  }
  const auto points = summarise(s, r);
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0].withBound, 2);
  EXPECT_NEAR(points[0].boundRms[0], 0.1, 1e-9);
  EXPECT_NEAR(points[0].boundRms[2], 0.2, 1e-9);
  EXPECT_NEAR(points[0].boundErrorRms[0], std::sqrt(0.05), 1e-9);
  // Range lies along the line of sight to (0.01, -0.02, 0.3): mostly z.
  EXPECT_GT(points[0].boundRms[3], 0.19);
  EXPECT_LT(points[0].boundRms[3], 0.2);
  const std::string t = formatBoundCheck(points);
  EXPECT_NE(t.find("| 0.2236 | 0.1000 | 2.24 |"), std::string::npos) << t;
  // A target under the bound says so.
  Preset p;
  p.targets.maxRmsXMm = 0.05;
  const auto checks = checkTargets(p, s, r, points);
  ASSERT_EQ(checks.size(), 1u);
  EXPECT_FALSE(checks[0].met);
  EXPECT_NE(checks[0].measured.find("bound itself above the target at 1 point"), std::string::npos)
      << checks[0].measured;
  r[0].boundValid = r[1].boundValid = false;
  EXPECT_EQ(formatBoundCheck(summarise(s, r)), "");
}

TEST(SweepReportTest, HalfTurnIsFlipped) {
  const Sample s = sampleAt(0, SweepAxis::kRoll, 90);
  const auto e = sampleError(
      s,
      resultOf(s, {0, 0, 0},
               Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()))));
  EXPECT_TRUE(e.flipped);
}

TEST(SweepReportTest, SummaryGroupsByPointAndCountsDetection) {
  std::vector<Sample> s = {sampleAt(0, SweepAxis::kDistance, 0.2),
                           sampleAt(1, SweepAxis::kDistance, 0.2),
                           sampleAt(2, SweepAxis::kDistance, 0.4)};
  std::vector<SampleResult> r = {resultOf(s[0], {0.001, 0, 0}, Eigen::Quaterniond::Identity()),
                                 resultOf(s[1], {-0.001, 0, 0}, Eigen::Quaterniond::Identity()),
                                 SampleResult{}};
  r[2].index = 2;
  r[2].status = SampleStatus::kTimeout;
  const auto points = summarise(s, r);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].samples, 2);
  EXPECT_EQ(points[0].found, 2);
  EXPECT_NEAR(points[0].rms[0], 1.0, 1e-9);
  EXPECT_NEAR(points[0].stddev[0], 1.0, 1e-9);
  EXPECT_NEAR(points[0].max[0], 1.0, 1e-9);
  EXPECT_EQ(points[1].found, 0);
  EXPECT_EQ(points[1].timeouts, 1);
  EXPECT_DOUBLE_EQ(points[1].detectionRate(), 0);
}

TEST(SweepReportTest, TargetsAreMissedByErrorsAndByPointsWithoutAPose) {
  Preset p;
  p.targets.maxRmsXMm = 0.5;
  p.targets.minDetectionRate = 0.99;
  std::vector<Sample> s = {sampleAt(0, SweepAxis::kDistance, 0.2)};
  std::vector<SampleResult> r = {resultOf(s[0], {0.0001, 0, 0}, Eigen::Quaterniond::Identity())};
  auto checks = checkTargets(p, s, r, summarise(s, r));
  ASSERT_EQ(checks.size(), 2u);
  EXPECT_TRUE(checks[0].met) << checks[0].measured;
  EXPECT_TRUE(checks[1].met) << checks[1].measured;
  r[0] = resultOf(s[0], {0.001, 0, 0}, Eigen::Quaterniond::Identity());
  checks = checkTargets(p, s, r, summarise(s, r));
  EXPECT_FALSE(checks[0].met) << checks[0].measured;
  r[0].status = SampleStatus::kNotFound;
  checks = checkTargets(p, s, r, summarise(s, r));
  EXPECT_FALSE(checks[0].met) << checks[0].measured;
  EXPECT_FALSE(checks[1].met) << checks[1].measured;
}

TEST(SweepReportTest, AngleTargetsIgnorePointsBeyondTheLimit) {
  Preset p;
  p.targets.maxRmsAngleDeg = 0.2;
  p.targets.angleLimitDeg = 70;
  std::vector<Sample> s = {sampleAt(0, SweepAxis::kPitch, 75)};
  std::vector<SampleResult> r = {resultOf(
      s[0], {0, 0, 0}, Eigen::Quaterniond(Eigen::AngleAxisd(1 * kDeg, Eigen::Vector3d::UnitX())))};
  s.push_back(sampleAt(1, SweepAxis::kPitch, 60));
  r.push_back(resultOf(s[1], {0, 0, 0}, Eigen::Quaterniond::Identity()));
  for (const auto& c : checkTargets(p, s, r, summarise(s, r))) EXPECT_TRUE(c.met) << c.what;
}

TEST(SweepReportTest, TagFlipThresholdIsThePresets) {
  // The other IPPE solution of a tag tilted by 5 degrees is about 10 degrees off: a flip for a
  // tag preset (5 degrees), not for a board's (90).
  const Sample s = sampleAt(0, SweepAxis::kPitch, 5);
  const auto r = resultOf(
      s, {0, 0, 0}, Eigen::Quaterniond(Eigen::AngleAxisd(10 * kDeg, Eigen::Vector3d::UnitX())));
  EXPECT_FALSE(sampleError(s, r).flipped);
  EXPECT_TRUE(sampleError(s, r, 5.0).flipped);
  EXPECT_EQ(summarise({s}, {r}, 5.0)[0].flipped, 1);
}

TEST(SweepReportTest, PositionRmsIsCheckedOnlyOutToItsDistance) {
  Preset p;
  p.targets.maxRmsPositionMm = 1.0;
  p.targets.positionLimitDistanceM = 1.0;
  std::vector<Sample> s = {sampleAt(0, SweepAxis::kDistance, 1.0),
                           sampleAt(1, SweepAxis::kDistance, 2.0)};
  // 3-4-0 mm: |p| = 0.5 mm at 1 m; 5 mm at 2 m, beyond the limit.
  std::vector<SampleResult> r = {
      resultOf(s[0], {0.0003, 0.0004, 0}, Eigen::Quaterniond::Identity()),
      resultOf(s[1], {0.003, 0.004, 0}, Eigen::Quaterniond::Identity())};
  auto checks = checkTargets(p, s, r, summarise(s, r));
  ASSERT_EQ(checks.size(), 1u);
  EXPECT_TRUE(checks[0].met) << checks[0].measured;
  EXPECT_NE(checks[0].measured.find("0.5000"), std::string::npos) << checks[0].measured;
  r[0] = resultOf(s[0], {0.0009, 0.0009, 0}, Eigen::Quaterniond::Identity());  // 1.27 mm
  checks = checkTargets(p, s, r, summarise(s, r));
  EXPECT_FALSE(checks[0].met) << checks[0].measured;
}

TEST(SweepReportTest, WorstSampleAndLostFramesAreChecked) {
  Preset p;
  p.targets.maxErrorMm = 0.5;
  p.targets.maxErrorDeg = 0.2;
  p.targets.maxLost = 0;
  std::vector<Sample> s = {sampleAt(0, SweepAxis::kYaw, 0), sampleAt(1, SweepAxis::kYaw, 1),
                           sampleAt(2, SweepAxis::kYaw, 2)};
  std::vector<SampleResult> r;
  for (const Sample& x : s)
    r.push_back(resultOf(x, {0.0001, 0, 0}, Eigen::Quaterniond::Identity()));
  auto checks = checkTargets(p, s, r, summarise(s, r));
  ASSERT_EQ(checks.size(), 3u);
  for (const auto& c : checks) EXPECT_TRUE(c.met) << c.what << ": " << c.measured;
  r[1] = resultOf(s[1], {0, 0.0006, 0},
                  Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * kDeg, Eigen::Vector3d::UnitY())));
  r[2].status = SampleStatus::kNotFound;
  checks = checkTargets(p, s, r, summarise(s, r));
  for (const auto& c : checks) EXPECT_FALSE(c.met) << c.what << ": " << c.measured;
  EXPECT_NE(checks[2].measured.find("1 lost of 3"), std::string::npos) << checks[2].measured;
}

TEST(SweepReportTest, DetectionIsTabulatedByViewAngle) {
  std::vector<Sample> s;
  std::vector<SampleResult> r;
  for (const double a : {5.0, 15.0, 17.0, 95.0, 170.0}) {
    s.push_back(sampleAt(static_cast<uint32_t>(s.size()), SweepAxis::kYaw, a));
    s.back().viewAngleDeg = a;
    r.push_back(resultOf(s.back(), {0, 0, 0}, Eigen::Quaterniond::Identity()));
  }
  r[2].status = SampleStatus::kNotFound;
  r[4].status = SampleStatus::kTimeout;
  const std::string t = formatViewAngles(s, r);
  EXPECT_NE(t.find("| 0-10 deg | 1 | 1 | 100.0 % |"), std::string::npos) << t;
  EXPECT_NE(t.find("| 10-20 deg | 2 | 1 | 50.0 % |"), std::string::npos) << t;
  EXPECT_NE(t.find("| 90 deg and more (from behind) | 2 | 1 | 50.0 % |"), std::string::npos) << t;
  EXPECT_EQ(t.find("20-30"), std::string::npos) << t;  // empty bins are left out
  // One bin's worth of angles, or none known (cubes): no table.
  s.resize(1);
  r.resize(1);
  EXPECT_EQ(formatViewAngles(s, r), "");
  s[0].viewAngleDeg = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(formatViewAngles(s, r), "");
}

TEST(SweepReportTest, SolveTimesGiveTheWorstCpuSampleAndSkipUnsolvedOnes) {
  std::vector<SampleResult> results(101);
  for (uint32_t i = 0; i < results.size(); ++i) {
    results[i].index = i;
    results[i].status = SampleStatus::kNotFound;
    results[i].solveMs = 2.0 * i;
    results[i].solveCpuMs = i;
  }
  results[40].solveCpuMs = 500;  // the worst
  results[7].status = SampleStatus::kTimeout;
  results[7].solveCpuMs = 900;  // not solved: not counted
  const std::string t = formatSolveTimes(results);
  EXPECT_NE(t.find("(100 samples)"), std::string::npos) << t;
  EXPECT_NE(t.find("| wall clock, ms | 102.00 | 198.00 | 200.00 |"), std::string::npos) << t;
  EXPECT_NE(t.find("| 500.00 (sample 40) |"), std::string::npos) << t;
  EXPECT_EQ(formatSolveTimes({}), "");
}

TEST(SweepReportTest, FalseDetectionsOfTheFirstFamilyAreBounded) {
  Preset p;
  p.target = TargetType::kNone;
  p.falseFamilies = {TagFamily::kTag36h11, TagFamily::kTag16h5};
  p.targets.maxFalseDetections = 0;
  std::vector<Sample> s = {sampleAt(0, SweepAxis::kEmpty, 2), sampleAt(1, SweepAxis::kEmpty, 2)};
  std::vector<SampleResult> r(2);
  r[0].status = r[1].status = SampleStatus::kNotFound;
  r[1].falsePosed[1] = 3;  // tag16h5's ghosts: reported, not bounded
  r[1].falseRaw[1] = 4;
  auto checks = checkTargets(p, s, r, summarise(s, r));
  ASSERT_EQ(checks.size(), 1u);
  EXPECT_TRUE(checks[0].met) << checks[0].measured;
  EXPECT_NE(checks[0].measured.find("tag16h5 (for contrast): 3 posed, 4 raw"), std::string::npos)
      << checks[0].measured;
  r[0].falsePosed[0] = 1;
  r[0].status = SampleStatus::kFound;
  checks = checkTargets(p, s, r, summarise(s, r));
  EXPECT_FALSE(checks[0].met) << checks[0].measured;
  EXPECT_NE(formatSummary(p, summarise(s, r)).find("| clutter | 2 | 1 |"), std::string::npos)
      << formatSummary(p, summarise(s, r));
}

}  // namespace
}  // namespace edgetrack::testbed
