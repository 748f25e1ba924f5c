// SPDX-License-Identifier: Apache-2.0
// A sweep's results: per-sample errors, the CSV, the summary per sweep point and the target checks.
#include "testbed/sweep_report.h"

#include "testbed/pose_bound.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>

#include <fmt/format.h>
#include <Eigen/Cholesky>

#include "tracker/observation.h"

namespace edgetrack::testbed {
namespace {

constexpr double kRad2Deg = 180.0 / std::numbers::pi;
// 95 % quantile of chi-square with 3 degrees of freedom.
constexpr double kChiSquare95 = 7.814727903251178;
const char* const kAxisNames[PointSummary::kErrors] = {
    "x_mm",    "y_mm",      "z_mm",   "roll_deg", "pitch_deg",
    "yaw_deg", "angle_deg", "pos_mm", "range_mm", "lateral_mm"};

Eigen::Quaterniond estimateOrientation(const SampleResult& r) {
  return Eigen::Quaterniond(r.orientationWxyz[0], r.orientationWxyz[1], r.orientationWxyz[2],
                            r.orientationWxyz[3])
      .normalized();
}

std::string valueText(SweepAxis axis, double value) {
  return axis == SweepAxis::kDistance ? fmt::format("{:.3f} m", value)
         : axis == SweepAxis::kEmpty  ? std::string(value == 0   ? "blank"
                                                    : value == 1 ? "noise"
                                                                 : "clutter")
         : axis == SweepAxis::kRepeat || axis == SweepAxis::kRandom
             ? std::string("(all)")
             : fmt::format("{:.0f} deg", value);
}

}  // namespace

SampleError sampleError(const Sample& sample, const SampleResult& result, double flipAngleDeg) {
  SampleError e;
  if (result.status != SampleStatus::kFound) return e;
  const Eigen::Vector3d d =
      Eigen::Vector3d(result.positionM[0], result.positionM[1], result.positionM[2]) -
      sample.truth.positionM;
  e.xMm = d.x() * 1e3;
  e.yMm = d.y() * 1e3;
  e.zMm = d.z() * 1e3;
  e.positionMm = d.norm() * 1e3;
  const double distance = sample.truth.positionM.norm();
  if (distance > 0) {
    const Eigen::Vector3d sight = sample.truth.positionM / distance;
    const double along = d.dot(sight);
    e.rangeMm = along * 1e3;
    e.lateralMm = (d - along * sight).norm() * 1e3;
  }
  const Eigen::Quaterniond q = estimateOrientation(result);
  const Eigen::Quaterniond delta = q * sample.truth.orientation.normalized().conjugate();
  const RollPitchYaw rpy = rollPitchYawFromOrientation(delta);
  e.rollDeg = rpy.rollRad * kRad2Deg;
  e.pitchDeg = rpy.pitchRad * kRad2Deg;
  e.yawDeg = rpy.yawRad * kRad2Deg;
  e.angleDeg = rotationAngleBetween(q, sample.truth.orientation) * kRad2Deg;
  e.flipped = e.angleDeg > flipAngleDeg;
  if (result.covarianceValid) {
    const Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> c(result.covariance);
    const Eigen::AngleAxisd turn(delta.normalized());
    const Eigen::Vector3d r = turn.angle() * turn.axis();
    const Eigen::LDLT<Eigen::Matrix3d> cp(c.topLeftCorner<3, 3>());
    const Eigen::LDLT<Eigen::Matrix3d> cr(c.bottomRightCorner<3, 3>());
    if (cp.info() == Eigen::Success && cp.isPositive()) e.neesPosition = d.dot(cp.solve(d));
    if (cr.info() == Eigen::Success && cr.isPositive()) e.neesOrientation = r.dot(cr.solve(r));
  }
  return e;
}

std::vector<PointSummary> summarise(const std::vector<Sample>& samples,
                                    const std::vector<SampleResult>& results, double flipAngleDeg) {
  // Keyed by (axis, value) in the order points first appear.
  std::vector<PointSummary> points;
  std::map<std::pair<int, double>, std::size_t> at;
  std::vector<std::vector<std::array<double, PointSummary::kErrors>>> errors;
  std::vector<double> ambiguitySum, tagSum, neesPositionSum, neesOrientationSum;
  std::vector<std::array<double, 8>> boundSum;  // bound variances, then squared errors: x y z range
  std::vector<double> solveMs;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Sample& s = samples[i];
    const auto key = std::make_pair(
        static_cast<int>(s.varied),
        s.varied == SweepAxis::kRandom || s.varied == SweepAxis::kRepeat ? 0.0 : s.value);
    // kEmpty frames have no pose: only their false detections are summed.
    auto it = at.find(key);
    if (it == at.end()) {
      it = at.emplace(key, points.size()).first;
      PointSummary p;
      p.axis = s.varied;
      p.value = key.second;
      p.distanceM = s.distanceM;
      points.push_back(p);
      errors.emplace_back();
      solveMs.push_back(0);
      ambiguitySum.push_back(0);
      tagSum.push_back(0);
      neesPositionSum.push_back(0);
      neesOrientationSum.push_back(0);
      boundSum.push_back({});
    }
    PointSummary& p = points[it->second];
    const SampleResult& r = results[i];
    ++p.samples;
    solveMs[it->second] += r.solveMs;
    if (r.status == SampleStatus::kTimeout) ++p.timeouts;
    if (s.varied == SweepAxis::kEmpty) {
      for (int k = 0; k < 4; ++k) {
        p.falsePosed[k] += static_cast<int>(r.falsePosed[k]);
        p.falseRaw[k] += static_cast<int>(r.falseRaw[k]);
      }
      p.falseBoards += static_cast<int>(r.falseBoards);
      if (r.status == SampleStatus::kFound) ++p.found;
      continue;
    }
    if (r.status != SampleStatus::kFound) continue;
    ++p.found;
    ambiguitySum[it->second] += r.ambiguity;
    tagSum[it->second] += r.tagCount;
    p.maxAmbiguity = std::max(p.maxAmbiguity, r.ambiguity);
    if ((r.flags & obsflags::kAmbiguous) != 0) ++p.ambiguous;
    if ((r.flags & obsflags::kTracked) != 0) ++p.tracked;
    const SampleError e = sampleError(s, r, flipAngleDeg);
    if (e.flipped) {
      ++p.flipped;
      continue;
    }
    if (std::isfinite(e.neesPosition) && std::isfinite(e.neesOrientation)) {
      ++p.withCovariance;
      neesPositionSum[it->second] += e.neesPosition;
      neesOrientationSum[it->second] += e.neesOrientation;
      if (e.neesPosition <= kChiSquare95) ++p.within95Position;
      if (e.neesOrientation <= kChiSquare95) ++p.within95Orientation;
    }
    if (r.boundValid) {
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> c(r.positionBound);
      const PositionBoundMm b = positionBoundMm(c, s.truth.positionM);
      const double err[4] = {e.xMm, e.yMm, e.zMm, e.rangeMm};
      const double bound[4] = {b.x, b.y, b.z, b.range};
      auto& sum = boundSum[it->second];
      for (int a = 0; a < 4; ++a) {
        sum[a] += bound[a] * bound[a];
        sum[4 + a] += err[a] * err[a];
      }
      ++p.withBound;
    }
    errors[it->second].push_back({e.xMm, e.yMm, e.zMm, e.rollDeg, e.pitchDeg, e.yawDeg, e.angleDeg,
                                  e.positionMm, e.rangeMm, e.lateralMm});
  }
  for (std::size_t k = 0; k < points.size(); ++k) {
    PointSummary& p = points[k];
    p.meanSolveMs = p.samples > 0 ? solveMs[k] / p.samples : 0;
    if (p.axis != SweepAxis::kEmpty && p.found > 0) {
      p.meanAmbiguity = ambiguitySum[k] / p.found;
      p.meanTags = tagSum[k] / p.found;
    }
    if (p.withCovariance > 0) {
      p.meanNeesPosition = neesPositionSum[k] / p.withCovariance;
      p.meanNeesOrientation = neesOrientationSum[k] / p.withCovariance;
    }
    for (int a = 0; a < 4 && p.withBound > 0; ++a) {
      p.boundRms[a] = std::sqrt(boundSum[k][a] / p.withBound);
      p.boundErrorRms[a] = std::sqrt(boundSum[k][4 + a] / p.withBound);
    }
    const auto& es = errors[k];
    if (es.empty()) continue;
    for (int a = 0; a < PointSummary::kErrors; ++a) {
      double sum = 0, sum2 = 0, mx = 0;
      for (const auto& e : es) {
        sum += e[a];
        sum2 += e[a] * e[a];
        mx = std::max(mx, std::abs(e[a]));
      }
      const double n = static_cast<double>(es.size());
      const double mean = sum / n;
      p.rms[a] = std::sqrt(sum2 / n);
      p.stddev[a] = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
      p.max[a] = mx;
    }
  }
  return points;
}

std::vector<TargetCheck> checkTargets(const Preset& preset, const std::vector<Sample>& samples,
                                      const std::vector<SampleResult>& results,
                                      const std::vector<PointSummary>& points) {
  const Targets& t = preset.targets;
  std::vector<TargetCheck> out;
  const auto worstOver = [&](int axis, double bound, const char* label, const char* unit,
                             bool angles) {
    if (!std::isfinite(bound)) return;
    double worst = 0;
    std::string where = "-";
    bool any = false;
    int empty = 0;
    std::string emptyAt;
    // Boards, position: the Cramer-Rao bound at the worst point, and the points where the
    // bound itself is above the target (no unbiased tracker meets it there).
    double worstBound = 0;
    int beyond = 0;
    std::string beyondAt;
    for (const PointSummary& p : points) {
      if (angles) {
        // The limit is on tilt (pitch, yaw); roll is checked over its whole range.
        const bool isAngleAxis = p.axis == SweepAxis::kPitch || p.axis == SweepAxis::kYaw;
        if (isAngleAxis && std::abs(p.value) > t.angleLimitDeg + 1e-9) continue;
      }
      if (p.found - p.flipped == 0) {
        // A point without a single pose cannot meet a bound on its error.
        ++empty;
        if (emptyAt.empty())
          emptyAt = fmt::format("{} {}", sweepAxisName(p.axis), valueText(p.axis, p.value));
        continue;
      }
      any = true;
      if (p.rms[axis] >= worst) {
        worst = p.rms[axis];
        where = fmt::format("{} {}", sweepAxisName(p.axis), valueText(p.axis, p.value));
        worstBound = axis < 3 && p.withBound > 0 ? p.boundRms[axis] : 0;
      }
      if (axis < 3 && p.withBound > 0 && p.boundRms[axis] > bound) {
        if (beyond++ == 0)
          beyondAt = fmt::format("{} {} ({:.4f} {})", sweepAxisName(p.axis),
                                 valueText(p.axis, p.value), p.boundRms[axis], unit);
      }
    }
    TargetCheck c;
    c.what = angles ? fmt::format("{} RMS <= {} {} at every point (tilt within +-{} deg)", label,
                                  bound, unit, t.angleLimitDeg)
                    : fmt::format("{} RMS <= {} {} at every point", label, bound, unit);
    c.measured = any ? fmt::format("worst {:.4f} {} ({})", worst, unit, where) : "no pose found";
    if (worstBound > 0) c.measured += fmt::format("; the bound there {:.4f} {}", worstBound, unit);
    if (beyond > 0) {
      c.measured += fmt::format("; the bound itself above the target at {} point(s), first {}",
                                beyond, beyondAt);
    }
    if (empty > 0)
      c.measured += fmt::format("; {} point(s) without any pose, first {}", empty, emptyAt);
    c.met = any && empty == 0 && worst <= bound;
    out.push_back(c);
  };
  worstOver(0, t.maxRmsXMm, "position x", "mm", false);
  worstOver(1, t.maxRmsYMm, "position y", "mm", false);
  worstOver(2, t.maxRmsZMm, "position z", "mm", false);
  worstOver(3, t.maxRmsAngleDeg, "roll", "deg", true);
  worstOver(4, t.maxRmsAngleDeg, "pitch", "deg", true);
  worstOver(5, t.maxRmsAngleDeg, "yaw", "deg", true);
  int found = 0, timeouts = 0, flipped = 0;
  for (const PointSummary& p : points) {
    found += p.found;
    timeouts += p.timeouts;
    flipped += p.flipped;
  }
  if (t.minDetectionRate > 0) {
    const double rate = samples.empty() ? 0 : static_cast<double>(found) / samples.size();
    double worstRate = 1;
    std::string where = "-";
    for (const PointSummary& p : points) {
      if (p.detectionRate() < worstRate) {
        worstRate = p.detectionRate();
        where = fmt::format("{} {}", sweepAxisName(p.axis), valueText(p.axis, p.value));
      }
    }
    out.push_back({fmt::format("{} found in >= {:.1f} % of the samples",
                               targetTypeName(preset.target), 100 * t.minDetectionRate),
                   fmt::format("{:.1f} % ({} of {}; {} timed out; worst point {:.0f} % at {})",
                               100 * rate, found, samples.size(), timeouts, 100 * worstRate, where),
                   rate >= t.minDetectionRate});
  }
  if (t.maxFlipped >= 0) {
    out.push_back(
        {fmt::format("at most {} flipped poses (error > {} deg)", t.maxFlipped, t.flipAngleDeg),
         fmt::format("{} flipped of {} found", flipped, found), flipped <= t.maxFlipped});
  }
  if (std::isfinite(t.maxRmsPositionMm)) {
    double worst = 0;
    std::string where = "-";
    int checked = 0, empty = 0;
    for (const PointSummary& p : points) {
      const double d = p.axis == SweepAxis::kDistance ? p.value : p.distanceM;
      if (p.axis == SweepAxis::kEmpty || d > t.positionLimitDistanceM + 1e-9) continue;
      ++checked;
      if (p.found - p.flipped == 0) {
        ++empty;
        continue;
      }
      if (p.rms[7] >= worst) {
        worst = p.rms[7];
        where = fmt::format("{} {}", sweepAxisName(p.axis), valueText(p.axis, p.value));
      }
    }
    TargetCheck c;
    c.what = std::isfinite(t.positionLimitDistanceM)
                 ? fmt::format("position error RMS <= {} mm at every point out to {} m",
                               t.maxRmsPositionMm, t.positionLimitDistanceM)
                 : fmt::format("position error RMS <= {} mm at every point", t.maxRmsPositionMm);
    c.measured = checked > empty ? fmt::format("worst {:.4f} mm ({})", worst, where)
                                 : std::string("no pose found");
    if (empty > 0) c.measured += fmt::format("; {} point(s) without any pose", empty);
    c.met = checked > empty && empty == 0 && worst <= t.maxRmsPositionMm;
    out.push_back(c);
  }
  if (std::isfinite(t.maxErrorMm) || std::isfinite(t.maxErrorDeg)) {
    // Every found sample, flipped ones too: a flip is the largest error of all.
    double worstMm = 0, worstDeg = 0;
    uint32_t atMm = 0, atDeg = 0;
    int n = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (samples[i].varied == SweepAxis::kEmpty || results[i].status != SampleStatus::kFound)
        continue;
      ++n;
      const SampleError e = sampleError(samples[i], results[i], t.flipAngleDeg);
      if (e.positionMm > worstMm) {
        worstMm = e.positionMm;
        atMm = samples[i].index;
      }
      if (e.angleDeg > worstDeg) {
        worstDeg = e.angleDeg;
        atDeg = samples[i].index;
      }
    }
    if (std::isfinite(t.maxErrorMm)) {
      out.push_back({fmt::format("position error <= {} mm in every sample", t.maxErrorMm),
                     n > 0
                         ? fmt::format("worst {:.4f} mm (sample {}) of {} found", worstMm, atMm, n)
                         : std::string("no pose found"),
                     n > 0 && worstMm <= t.maxErrorMm});
    }
    if (std::isfinite(t.maxErrorDeg)) {
      out.push_back(
          {fmt::format("orientation error <= {} deg in every sample", t.maxErrorDeg),
           n > 0 ? fmt::format("worst {:.4f} deg (sample {}) of {} found", worstDeg, atDeg, n)
                 : std::string("no pose found"),
           n > 0 && worstDeg <= t.maxErrorDeg});
    }
  }
  if (t.maxLost >= 0) {
    int lost = 0, n = 0;
    uint32_t first = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (samples[i].varied == SweepAxis::kEmpty) continue;
      ++n;
      if (results[i].status != SampleStatus::kFound) {
        if (lost++ == 0) first = samples[i].index;
      }
    }
    out.push_back({fmt::format("at most {} lost frames (no pose)", t.maxLost),
                   lost > 0 ? fmt::format("{} lost of {} (first: sample {})", lost, n, first)
                            : fmt::format("0 lost of {}", n),
                   lost <= t.maxLost});
  }
  if (t.maxFalseBoards >= 0) {
    int ghosts = 0, frames = 0;
    for (const PointSummary& p : points) {
      if (p.axis != SweepAxis::kEmpty) continue;
      frames += p.samples;
      ghosts += p.falseBoards;
    }
    out.push_back({fmt::format("at most {} false {} boards over the empty frames", t.maxFalseBoards,
                               preset.falseBoardText),
                   fmt::format("{} found over {} frames", ghosts, frames),
                   frames > 0 && ghosts <= t.maxFalseBoards});
  }
  if (t.maxFalseDetections >= 0) {
    int posed[4] = {}, raw[4] = {}, frames = 0;
    for (const PointSummary& p : points) {
      if (p.axis != SweepAxis::kEmpty) continue;
      frames += p.samples;
      for (int k = 0; k < 4; ++k) {
        posed[k] += p.falsePosed[k];
        raw[k] += p.falseRaw[k];
      }
    }
    std::string others;
    for (std::size_t k = 1; k < preset.falseFamilies.size() && k < 4; ++k) {
      others += fmt::format("; {} (for contrast): {} posed, {} raw",
                            tagFamilyName(preset.falseFamilies[k]), posed[k], raw[k]);
    }
    const char* family =
        preset.falseFamilies.empty() ? "?" : tagFamilyName(preset.falseFamilies[0]);
    out.push_back(
        {fmt::format("at most {} false {} detections over the empty frames", t.maxFalseDetections,
                     family),
         fmt::format("{} posed ({} raw) over {} frames{}", posed[0], raw[0], frames, others),
         frames > 0 && posed[0] <= t.maxFalseDetections});
  }
  if (std::isfinite(t.maxRepeatSpreadMm)) {
    // Repeats of the same pose: the largest difference between any two estimates.
    double lo[3] = {1e30, 1e30, 1e30}, hi[3] = {-1e30, -1e30, -1e30};
    int n = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (samples[i].varied != SweepAxis::kRepeat || results[i].status != SampleStatus::kFound)
        continue;
      ++n;
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], results[i].positionM[a] * 1e3);
        hi[a] = std::max(hi[a], results[i].positionM[a] * 1e3);
      }
    }
    const double spread = n > 0 ? std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]}) : 0;
    out.push_back({fmt::format("repeats of one pose differ by <= {} mm", t.maxRepeatSpreadMm),
                   n > 0 ? fmt::format("{:.3g} mm over {} repeats", spread, n) : "no pose found",
                   n > 0 && spread <= t.maxRepeatSpreadMm});
  }
  return out;
}

bool writeSamplesCsv(const std::string& path, const Preset& preset,
                     const std::vector<Sample>& samples, const std::vector<SampleResult>& results,
                     std::string* error) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    if (error != nullptr) *error = fmt::format("{}: cannot write", path);
    return false;
  }
  std::fprintf(f,
               "index,varied,value,distance_m,u_px,v_px,roll_deg,pitch_deg,yaw_deg,"
               "true_x_mm,true_y_mm,true_z_mm,true_qw,true_qx,true_qy,true_qz,"
               "status,found,est_x_mm,est_y_mm,est_z_mm,est_qw,est_qx,est_qy,est_qz,"
               "err_x_mm,err_y_mm,err_z_mm,err_roll_deg,err_pitch_deg,err_yaw_deg,err_angle_deg,"
               "flipped,reprojection_px,corners,flags,render_ms,effects_ms,solve_ms,"
               "profile,fast_check,read_noise_sigma,full_well_electrons,defocus_sigma_px,"
               "motion_blur_px,motion_blur_angle_deg,exposure,contrast,background,clutter_seed,"
               "light_x,light_y,light_z,ambient,diffuse,k1,k2,p1,p2,k3,supersamples,seed,"
               "target,lane,ambiguity,ambiguous,tracked,tag_count,err_pos_mm,"
               "false_posed_0,false_raw_0,false_posed_1,false_raw_1,view_angle_deg,"
               "err_range_mm,err_lateral_mm,nees_position,nees_orientation,bound_x_mm,bound_y_mm,"
               "bound_z_mm,bound_range_mm,centred_profiles_below_px,solve_cpu_ms\n");
  const Realism& re = preset.realism;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Sample& s = samples[i];
    const SampleResult& r = results[i];
    const SampleError e = sampleError(s, r, preset.targets.flipAngleDeg);
    const bool found = r.status == SampleStatus::kFound;
    const Eigen::Quaterniond q = s.truth.orientation.normalized();
    std::fprintf(f, "%u,%s,%.6g,%.6f,%.3f,%.3f,%.4f,%.4f,%.4f,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f,",
                 s.index, sweepAxisName(s.varied), s.value, s.distanceM, s.uPx, s.vPx, s.rollDeg,
                 s.pitchDeg, s.yawDeg, s.truth.positionM.x() * 1e3, s.truth.positionM.y() * 1e3,
                 s.truth.positionM.z() * 1e3, q.w(), q.x(), q.y(), q.z());
    if (found) {
      std::fprintf(f,
                   "%s,1,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%d,",
                   sampleStatusName(r.status), r.positionM[0] * 1e3, r.positionM[1] * 1e3,
                   r.positionM[2] * 1e3, r.orientationWxyz[0], r.orientationWxyz[1],
                   r.orientationWxyz[2], r.orientationWxyz[3], e.xMm, e.yMm, e.zMm, e.rollDeg,
                   e.pitchDeg, e.yawDeg, e.angleDeg, e.flipped ? 1 : 0);
    } else {
      std::fprintf(f, "%s,0,,,,,,,,,,,,,,,,", sampleStatusName(r.status));
    }
    std::fprintf(f, "%.5f,%u,%u,%.3f,%.3f,%.3f,", r.reprojectionPx, r.corners, r.flags, r.renderMs,
                 r.effectsMs, r.solveMs);
    std::fprintf(f, "%s,%d,%g,%g,%g,%g,%.2f,%g,%g,%s,%u,%g,%g,%g,%g,%g,%g,%g,%g,%g,%g,%d,%llu,",
                 preset.profile.c_str(), preset.fastCheck ? 1 : 0, re.sensor.readNoiseSigma,
                 re.sensor.fullWellElectrons, re.sensor.defocusSigmaPx, re.sensor.motionBlurPx,
                 s.motionBlurAngleDeg, re.sensor.exposure, re.sensor.contrast,
                 re.background.c_str(), re.background == "clutter" ? s.clutterSeed : 0,
                 re.lightDirection[0], re.lightDirection[1], re.lightDirection[2], re.ambient,
                 re.diffuse, re.distortion[0], re.distortion[1], re.distortion[2], re.distortion[3],
                 re.distortion[4], re.supersamples, static_cast<unsigned long long>(s.seed));
    std::fprintf(f, "%s,%u,%.5f,%d,%d,%u,", targetTypeName(preset.target), s.lane, r.ambiguity,
                 (r.flags & obsflags::kAmbiguous) != 0 ? 1 : 0,
                 (r.flags & obsflags::kTracked) != 0 ? 1 : 0, r.tagCount);
    if (found) {
      std::fprintf(f, "%.6f,", e.positionMm);
    } else {
      std::fprintf(f, ",");
    }
    std::fprintf(f, "%u,%u,%u,%u,", r.falsePosed[0], r.falseRaw[0], r.falsePosed[1], r.falseRaw[1]);
    if (std::isfinite(s.viewAngleDeg)) std::fprintf(f, "%.3f", s.viewAngleDeg);
    if (found) {
      std::fprintf(f, ",%.6f,%.6f", e.rangeMm, e.lateralMm);
    } else {
      std::fprintf(f, ",,");
    }
    if (std::isfinite(e.neesPosition) && std::isfinite(e.neesOrientation)) {
      std::fprintf(f, ",%.4f,%.4f", e.neesPosition, e.neesOrientation);
    } else {
      std::fprintf(f, ",,");
    }
    if (r.boundValid) {
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> c(r.positionBound);
      const PositionBoundMm b = positionBoundMm(c, s.truth.positionM);
      std::fprintf(f, ",%.6f,%.6f,%.6f,%.6f", b.x, b.y, b.z, b.range);
    } else {
      std::fprintf(f, ",,,,");
    }
    std::fprintf(f, ",%g,%.3f\n", preset.centredProfilesBelowPx, r.solveCpuMs);
  }
  const bool ok = std::fclose(f) == 0;
  if (!ok && error != nullptr) *error = fmt::format("{}: write failed", path);
  return ok;
}

bool writeSummaryCsv(const std::string& path, const std::vector<PointSummary>& points,
                     std::string* error) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    if (error != nullptr) *error = fmt::format("{}: cannot write", path);
    return false;
  }
  std::fprintf(f, "axis,value,samples,found,timeouts,flipped,detection_rate");
  for (const char* a : kAxisNames) std::fprintf(f, ",rms_%s,std_%s,max_%s", a, a, a);
  std::fprintf(f,
               ",mean_solve_ms,distance_m,mean_ambiguity,max_ambiguity,ambiguous,tracked,"
               "mean_tags,false_posed_0,false_raw_0,false_posed_1,false_raw_1,with_covariance,"
               "mean_nees_position,mean_nees_orientation,within95_position,within95_orientation,"
               "with_bound,bound_x_mm,bound_y_mm,bound_z_mm,bound_range_mm\n");
  for (const PointSummary& p : points) {
    std::fprintf(f, "%s,%.6g,%d,%d,%d,%d,%.4f", sweepAxisName(p.axis), p.value, p.samples, p.found,
                 p.timeouts, p.flipped, p.detectionRate());
    for (int a = 0; a < PointSummary::kErrors; ++a) {
      std::fprintf(f, ",%.6f,%.6f,%.6f", p.rms[a], p.stddev[a], p.max[a]);
    }
    std::fprintf(f, ",%.3f,%.4f,%.5f,%.5f,%d,%d,%.3f,%d,%d,%d,%d", p.meanSolveMs, p.distanceM,
                 p.meanAmbiguity, p.maxAmbiguity, p.ambiguous, p.tracked, p.meanTags,
                 p.falsePosed[0], p.falseRaw[0], p.falsePosed[1], p.falseRaw[1]);
    std::fprintf(f, ",%d,%.4f,%.4f,%d,%d", p.withCovariance, p.meanNeesPosition,
                 p.meanNeesOrientation, p.within95Position, p.within95Orientation);
    std::fprintf(f, ",%d,%.6f,%.6f,%.6f,%.6f\n", p.withBound, p.boundRms[0], p.boundRms[1],
                 p.boundRms[2], p.boundRms[3]);
  }
  const bool ok = std::fclose(f) == 0;
  if (!ok && error != nullptr) *error = fmt::format("{}: write failed", path);
  return ok;
}

std::string formatSummary(const std::vector<PointSummary>& points) {
  std::string s =
      "| point | n | found | RMS x mm | RMS y mm | RMS z mm | max \\|p\\| mm | RMS range mm | RMS "
      "lateral mm | RMS roll deg | RMS pitch deg | RMS yaw deg | max angle deg | flipped | solve "
      "ms |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const PointSummary& p : points) {
    const double maxPos = std::max({p.max[0], p.max[1], p.max[2]});
    s += fmt::format(
        "| {} {} | {} | {:.0f} % | {:.4f} | {:.4f} | {:.4f} | {:.4f} | {:.4f} | {:.4f} | {:.4f} "
        "| {:.4f} | {:.4f} | {:.4f} | {} | {:.1f} |\n",
        sweepAxisName(p.axis), valueText(p.axis, p.value), p.samples, 100 * p.detectionRate(),
        p.rms[0], p.rms[1], p.rms[2], maxPos, p.rms[8], p.rms[9], p.rms[3], p.rms[4], p.rms[5],
        p.max[6], p.flipped, p.meanSolveMs);
  }
  return s;
}

std::string formatSummary(const Preset& preset, const std::vector<PointSummary>& points) {
  if (preset.target == TargetType::kBoard) return formatSummary(points);
  if (preset.target == TargetType::kNone) {
    std::string s = "| scene | frames |";
    std::string rule = "|---|---|";
    for (TagFamily f : preset.falseFamilies) {
      s += fmt::format(" {} posed | {} raw |", tagFamilyName(f), tagFamilyName(f));
      rule += "---|---|";
    }
    s += " solve ms |\n" + rule + "---|\n";
    for (const PointSummary& p : points) {
      s += fmt::format("| {} | {} |", valueText(p.axis, p.value), p.samples);
      for (std::size_t k = 0; k < preset.falseFamilies.size() && k < 4; ++k) {
        s += fmt::format(" {} | {} |", p.falsePosed[k], p.falseRaw[k]);
      }
      s += fmt::format(" {:.1f} |\n", p.meanSolveMs);
    }
    return s;
  }
  std::string s =
      "| point | n | found | RMS x mm | RMS y mm | RMS z mm | RMS \\|p\\| mm | max \\|p\\| mm | "
      "RMS roll deg | RMS pitch deg | RMS yaw deg | max angle deg | flipped | ambiguity mean / "
      "max | flagged ambiguous | tracked | tags | solve ms |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const PointSummary& p : points) {
    s += fmt::format(
        "| {} {} | {} | {:.1f} % | {:.4f} | {:.4f} | {:.4f} | {:.4f} | {:.4f} | {:.4f} | {:.4f} "
        "| {:.4f} | {:.4f} | {} | {:.3f} / {:.3f} | {} | {} | {:.1f} | {:.1f} |\n",
        sweepAxisName(p.axis), valueText(p.axis, p.value), p.samples, 100 * p.detectionRate(),
        p.rms[0], p.rms[1], p.rms[2], p.rms[7], p.max[7], p.rms[3], p.rms[4], p.rms[5], p.max[6],
        p.flipped, p.meanAmbiguity, p.maxAmbiguity, p.ambiguous, p.tracked, p.meanTags,
        p.meanSolveMs);
  }
  return s;
}

std::string formatCovarianceCheck(const std::vector<PointSummary>& points) {
  // All points together, then each point with enough samples to say something (sequence presets
  // have one a point).
  constexpr int kMinPerPoint = 10;
  PointSummary all;
  double neesPosition = 0, neesOrientation = 0;
  for (const PointSummary& p : points) {
    all.withCovariance += p.withCovariance;
    all.within95Position += p.within95Position;
    all.within95Orientation += p.within95Orientation;
    neesPosition += p.meanNeesPosition * p.withCovariance;
    neesOrientation += p.meanNeesOrientation * p.withCovariance;
  }
  if (all.withCovariance == 0) return {};
  all.meanNeesPosition = neesPosition / all.withCovariance;
  all.meanNeesOrientation = neesOrientation / all.withCovariance;
  std::string s =
      "| point | with covariance | position: mean NEES (3 if honest) | inside 95 % | "
      "orientation: mean NEES | inside 95 % |\n"
      "|---|---|---|---|---|---|\n";
  const auto row = [&](const std::string& name, const PointSummary& p) {
    const double n = p.withCovariance;
    s += fmt::format("| {} | {} | {:.2f} | {:.1f} % | {:.2f} | {:.1f} % |\n", name,
                     p.withCovariance, p.meanNeesPosition, 100 * p.within95Position / n,
                     p.meanNeesOrientation, 100 * p.within95Orientation / n);
  };
  row("(all)", all);
  for (const PointSummary& p : points) {
    if (p.withCovariance < kMinPerPoint) continue;
    row(fmt::format("{} {}", sweepAxisName(p.axis), valueText(p.axis, p.value)), p);
  }
  return s;
}

std::string formatBoundCheck(const std::vector<PointSummary>& points) {
  bool any = false;
  for (const PointSummary& p : points) any = any || p.withBound > 0;
  if (!any) return {};
  std::string s =
      "| point | with bound | RMS x mm | bound x mm | x / bound | RMS z mm | bound z mm | z / "
      "bound "
      "| RMS range mm | bound range mm | range / bound |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n";
  const auto ratio = [](double err, double bound) {
    return bound > 0 ? fmt::format("{:.2f}", err / bound) : std::string("-");
  };
  for (const PointSummary& p : points) {
    if (p.withBound == 0) continue;
    s += fmt::format(
        "| {} {} | {} | {:.4f} | {:.4f} | {} | {:.4f} | {:.4f} | {} | {:.4f} | {:.4f} "
        "| {} |\n",
        sweepAxisName(p.axis), valueText(p.axis, p.value), p.withBound, p.boundErrorRms[0],
        p.boundRms[0], ratio(p.boundErrorRms[0], p.boundRms[0]), p.boundErrorRms[2], p.boundRms[2],
        ratio(p.boundErrorRms[2], p.boundRms[2]), p.boundErrorRms[3], p.boundRms[3],
        ratio(p.boundErrorRms[3], p.boundRms[3]));
  }
  return s;
}

std::string formatViewAngles(const std::vector<Sample>& samples,
                             const std::vector<SampleResult>& results) {
  constexpr int kBins = 10;  // 10 degrees each; the last holds everything seen from behind
  int n[kBins] = {};
  int found[kBins] = {};
  double lo = 180, hi = 0;
  for (std::size_t i = 0; i < samples.size() && i < results.size(); ++i) {
    const double a = samples[i].viewAngleDeg;
    if (!std::isfinite(a)) continue;
    lo = std::min(lo, a);
    hi = std::max(hi, a);
    const int b = std::min(kBins - 1, static_cast<int>(a / 10));
    ++n[b];
    if (results[i].status == SampleStatus::kFound) ++found[b];
  }
  if (!(hi - lo >= 10)) return {};
  std::string s =
      "| view angle (line of sight to the target's normal) | n | found | detection |\n"
      "|---|---|---|---|\n";
  for (int b = 0; b < kBins; ++b) {
    if (n[b] == 0) continue;
    const std::string range = b + 1 < kBins ? fmt::format("{}-{} deg", 10 * b, 10 * b + 10)
                                            : fmt::format("{} deg and more (from behind)", 10 * b);
    s += fmt::format("| {} | {} | {} | {:.1f} % |\n", range, n[b], found[b],
                     100.0 * found[b] / n[b]);
  }
  return s;
}

std::string formatSolveTimes(const std::vector<SampleResult>& results) {
  std::vector<double> wall, cpu;
  wall.reserve(results.size());
  cpu.reserve(results.size());
  uint32_t worst = 0;
  double worstCpu = -1;
  for (const SampleResult& r : results) {
    if (r.status == SampleStatus::kError || r.status == SampleStatus::kTimeout) continue;
    wall.push_back(r.solveMs);
    cpu.push_back(r.solveCpuMs);
    if (r.solveCpuMs > worstCpu) {
      worstCpu = r.solveCpuMs;
      worst = r.index;
    }
  }
  if (wall.empty()) return {};
  const auto quantile = [](std::vector<double>& v, double q) {
    const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
  };
  const double wallMax = *std::max_element(wall.begin(), wall.end());
  return fmt::format(
      "| solve time per sample ({} samples) | p50 | p99 | max |\n|---|---|---|---|\n"
      "| wall clock, ms | {:.2f} | {:.2f} | {:.2f} |\n"
      "| CPU of the tracker's thread, ms | {:.2f} | {:.2f} | {:.2f} (sample {}) |\n",
      wall.size(), quantile(wall, 0.5), quantile(wall, 0.99), wallMax, quantile(cpu, 0.5),
      quantile(cpu, 0.99), worstCpu, worst);
}

std::string formatChecks(const std::vector<TargetCheck>& checks) {
  std::string s;
  for (const TargetCheck& c : checks) {
    s += fmt::format("{} {}: {}\n", c.met ? "met   " : "MISSED", c.what, c.measured);
  }
  return s;
}

}  // namespace edgetrack::testbed
