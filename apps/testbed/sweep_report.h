// SPDX-License-Identifier: Apache-2.0
// A sweep's results: per-sample errors, the CSV, the summary per sweep point and the target checks.
#pragma once

#include <string>
#include <vector>

#include "apps/testbed/preset.h"
#include "apps/testbed/sweep_runner.h"

namespace edgetrack::testbed {

/// Estimate minus truth of one found sample. Position: of the board's origin, camera frame, mm.
/// Angles: the rotation taking the true orientation to the estimated one, in the camera frame,
/// as roll (about z), pitch (about x), yaw (about y), degrees; `angleDeg` is its total angle.
struct SampleError {
  double xMm = 0, yMm = 0, zMm = 0;
  double rollDeg = 0, pitchDeg = 0, yawDeg = 0;
  double angleDeg = 0;
  bool flipped = false;  ///< turned by more than 90 degrees: a wrong origin or a mirrored pose
};
SampleError sampleError(const Sample& sample, const SampleResult& result);

/// Statistics of one sweep point (all samples sharing the varied variable's value).
struct PointSummary {
  SweepAxis axis = SweepAxis::kRepeat;
  double value = 0;
  int samples = 0;
  int found = 0;
  int timeouts = 0;
  int flipped = 0;
  /// x, y, z (mm), roll, pitch, yaw (deg), angle (deg): over found, unflipped samples.
  double rms[7] = {}, stddev[7] = {}, max[7] = {};
  double meanSolveMs = 0;
  double detectionRate() const { return samples > 0 ? static_cast<double>(found) / samples : 0; }
};
std::vector<PointSummary> summarise(const std::vector<Sample>& samples,
                                    const std::vector<SampleResult>& results);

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
/// The summary as a Markdown table (what `edgetrack sweep` prints and writes to summary.md).
std::string formatSummary(const std::vector<PointSummary>& points);
std::string formatChecks(const std::vector<TargetCheck>& checks);

}  // namespace edgetrack::testbed
