// SPDX-License-Identifier: Apache-2.0
// A sweep's results: per-sample errors, the CSV, the summary per sweep point and the target checks.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "testbed/preset.h"
#include "testbed/sweep_runner.h"

namespace edgetrack::testbed {

/// Estimate minus truth of one found sample. Position: of the board's origin, camera frame, mm.
/// Angles: the rotation taking the true orientation to the estimated one, in the camera frame,
/// as roll (about z), pitch (about x), yaw (about y), degrees; `angleDeg` is its total angle.
struct SampleError {
  double xMm = 0, yMm = 0, zMm = 0;
  double rollDeg = 0, pitchDeg = 0, yawDeg = 0;
  double angleDeg = 0;
  double positionMm = 0;  ///< length of the position error
  /// The position error split along the line of sight (camera centre to the true origin):
  /// `rangeMm` its signed part along it (+ = estimated farther), `lateralMm` the length of the
  /// rest. A single camera measures range far less well than direction, so at the frame's
  /// edges, where the line of sight leans ~45 degrees, a range error is nearly as large in x.
  double rangeMm = 0, lateralMm = 0;
  /// The error weighed by the covariance published with the pose (NaN without one): e^T C^-1 e
  /// over the position and over the orientation (its rotation vector, camera frame). An honest
  /// covariance gives 3 on average and leaves 5 % of samples beyond 7.81 (chi-square, 3 dof).
  double neesPosition = std::numeric_limits<double>::quiet_NaN();
  double neesOrientation = std::numeric_limits<double>::quiet_NaN();
  /// turned by more than flipAngleDeg (Targets::flipAngleDeg): a board's wrong origin, a
  /// mirrored pose, a tag's other IPPE solution
  bool flipped = false;
};
SampleError sampleError(const Sample& sample, const SampleResult& result,
                        double flipAngleDeg = 90.0);

/// Statistics of one sweep point (all samples sharing the varied variable's value).
struct PointSummary {
  SweepAxis axis = SweepAxis::kRepeat;
  double value = 0;
  int samples = 0;
  int found = 0;
  int timeouts = 0;
  int flipped = 0;
  /// x, y, z (mm), roll, pitch, yaw (deg), angle (deg), |position|, range, lateral (mm; see
  /// SampleError): over found, unflipped samples.
  static constexpr int kErrors = 10;
  double rms[kErrors] = {}, stddev[kErrors] = {}, max[kErrors] = {};
  double meanSolveMs = 0;
  double distanceM = 0;  ///< of the point's samples (all share it unless distance varies)
  /// Tags and cubes: TargetObservation::ambiguity over found samples, how many were flagged
  /// kAmbiguous, came from tracking mode, and the mean number of tags used.
  double meanAmbiguity = 0, maxAmbiguity = 0;
  /// Found, unflipped samples with a covariance, the mean NEES of their position and
  /// orientation (SampleError), and how many lie inside the 95 % ellipsoid of each.
  int withCovariance = 0;
  double meanNeesPosition = 0, meanNeesOrientation = 0;
  int within95Position = 0, within95Orientation = 0;
  /// Boards: found, unflipped samples with a Cramer-Rao bound (SampleResult::positionBound),
  /// and the bound's RMS over them (the root of the mean variance) on x, y, z and range, mm: no
  /// unbiased tracker's RMS error over the same frames can be below it. `boundErrorRms` is the
  /// tracker's RMS error on the same four over the same samples.
  int withBound = 0;
  double boundRms[4] = {}, boundErrorRms[4] = {};
  int ambiguous = 0;
  int tracked = 0;
  double meanTags = 0;
  /// kEmpty: posed and raw false detections per Preset::falseFamilies entry.
  int falsePosed[4] = {}, falseRaw[4] = {};
  int falseBoards = 0;  ///< kEmpty: boards found (Preset::falseBoard)
  double detectionRate() const { return samples > 0 ? static_cast<double>(found) / samples : 0; }
};
std::vector<PointSummary> summarise(const std::vector<Sample>& samples,
                                    const std::vector<SampleResult>& results,
                                    double flipAngleDeg = 90.0);

/// One target and whether the sweep met it.
struct TargetCheck {
  std::string what;      ///< "position RMS z <= 0.5 mm at every point"
  std::string measured;  ///< "worst 0.31 mm (distance 0.75)"
  bool met = false;
};
std::vector<TargetCheck> checkTargets(const Preset& preset, const std::vector<Sample>& samples,
                                      const std::vector<SampleResult>& results,
                                      const std::vector<PointSummary>& points);

/// samples.csv: one row per sample (variables, truth, estimate, errors, timing, render settings).
bool writeSamplesCsv(const std::string& path, const Preset& preset,
                     const std::vector<Sample>& samples, const std::vector<SampleResult>& results,
                     std::string* error);
/// summary.csv: one row per sweep point.
bool writeSummaryCsv(const std::string& path, const std::vector<PointSummary>& points,
                     std::string* error);
/// The summary as a Markdown table (what `edgetrack sweep` prints and writes to summary.md);
/// with `preset`, tag columns (ambiguity, tags used) and, for kEmpty, false detections.
std::string formatSummary(const std::vector<PointSummary>& points);
std::string formatSummary(const Preset& preset, const std::vector<PointSummary>& points);
/// Markdown table of detection against Sample::viewAngleDeg in 10-degree bins (the last, 90
/// and more, seen from behind): how steep a view the tracker reaches, whatever mix of pitch,
/// yaw and screen position made it. Empty when the samples span less than 10 degrees.
/// Markdown table of the covariance check (PointSummary::meanNeesPosition...): all points, then
/// each with 10 or more samples that carried a covariance; empty when none did.
std::string formatCovarianceCheck(const std::vector<PointSummary>& points);
/// Markdown table of the tracker's RMS error against the Cramer-Rao bound (PointSummary::
/// boundRms) per point, with their ratio (1 = as good as any unbiased tracker can be); empty
/// when no sample had a bound.
std::string formatBoundCheck(const std::vector<PointSummary>& points);
/// Wall-clock and CPU time of the tracker per sample (SampleResult::solveMs, solveCpuMs): p50,
/// p99 and max, and the sample that took the most CPU, as a Markdown table; empty if no sample
/// was solved.
std::string formatSolveTimes(const std::vector<SampleResult>& results);

std::string formatViewAngles(const std::vector<Sample>& samples,
                             const std::vector<SampleResult>& results);
std::string formatChecks(const std::vector<TargetCheck>& checks);

}  // namespace edgetrack::testbed
