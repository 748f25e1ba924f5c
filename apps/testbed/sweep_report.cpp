// SPDX-License-Identifier: Apache-2.0
// A sweep's results: per-sample errors, the CSV, the summary per sweep point and the target checks.
#include "apps/testbed/sweep_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>

#include <fmt/format.h>

#include "tracker/observation.h"

namespace edgetrack::testbed {
namespace {

constexpr double kRad2Deg = 180.0 / std::numbers::pi;
const char* const kAxisNames[7] = {"x_mm",      "y_mm",    "z_mm",     "roll_deg",
                                   "pitch_deg", "yaw_deg", "angle_deg"};

Eigen::Quaterniond estimateOrientation(const SampleResult& r) {
  return Eigen::Quaterniond(r.orientationWxyz[0], r.orientationWxyz[1], r.orientationWxyz[2],
                            r.orientationWxyz[3])
      .normalized();
}

std::string valueText(SweepAxis axis, double value) {
  return axis == SweepAxis::kDistance ? fmt::format("{:.3f} m", value)
         : axis == SweepAxis::kRepeat || axis == SweepAxis::kRandom
             ? std::string("(all)")
             : fmt::format("{:.0f} deg", value);
}

}  // namespace

SampleError sampleError(const Sample& sample, const SampleResult& result) {
  SampleError e;
  if (result.status != SampleStatus::kFound) return e;
  const Eigen::Vector3d d =
      Eigen::Vector3d(result.positionM[0], result.positionM[1], result.positionM[2]) -
      sample.truth.positionM;
  e.xMm = d.x() * 1e3;
  e.yMm = d.y() * 1e3;
  e.zMm = d.z() * 1e3;
  const Eigen::Quaterniond q = estimateOrientation(result);
  const Eigen::Quaterniond delta = q * sample.truth.orientation.normalized().conjugate();
  const RollPitchYaw rpy = rollPitchYawFromOrientation(delta);
  e.rollDeg = rpy.rollRad * kRad2Deg;
  e.pitchDeg = rpy.pitchRad * kRad2Deg;
  e.yawDeg = rpy.yawRad * kRad2Deg;
  e.angleDeg = rotationAngleBetween(q, sample.truth.orientation) * kRad2Deg;
  e.flipped = e.angleDeg > 90.0;
  return e;
}

std::vector<PointSummary> summarise(const std::vector<Sample>& samples,
                                    const std::vector<SampleResult>& results) {
  // Keyed by (axis, value) in the order points first appear.
  std::vector<PointSummary> points;
  std::map<std::pair<int, double>, std::size_t> at;
  std::vector<std::vector<std::array<double, 7>>> errors;
  std::vector<double> solveMs;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Sample& s = samples[i];
    const auto key = std::make_pair(
        static_cast<int>(s.varied),
        s.varied == SweepAxis::kRandom || s.varied == SweepAxis::kRepeat ? 0.0 : s.value);
    auto it = at.find(key);
    if (it == at.end()) {
      it = at.emplace(key, points.size()).first;
      PointSummary p;
      p.axis = s.varied;
      p.value = key.second;
      points.push_back(p);
      errors.emplace_back();
      solveMs.push_back(0);
    }
    PointSummary& p = points[it->second];
    const SampleResult& r = results[i];
    ++p.samples;
    solveMs[it->second] += r.solveMs;
    if (r.status == SampleStatus::kTimeout) ++p.timeouts;
    if (r.status != SampleStatus::kFound) continue;
    ++p.found;
    const SampleError e = sampleError(s, r);
    if (e.flipped) {
      ++p.flipped;
      continue;
    }
    errors[it->second].push_back(
        {e.xMm, e.yMm, e.zMm, e.rollDeg, e.pitchDeg, e.yawDeg, e.angleDeg});
  }
  for (std::size_t k = 0; k < points.size(); ++k) {
    PointSummary& p = points[k];
    p.meanSolveMs = p.samples > 0 ? solveMs[k] / p.samples : 0;
    const auto& es = errors[k];
    if (es.empty()) continue;
    for (int a = 0; a < 7; ++a) {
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
      }
    }
    TargetCheck c;
    c.what = angles ? fmt::format("{} RMS <= {} {} at every point (tilt within +-{} deg)", label,
                                  bound, unit, t.angleLimitDeg)
                    : fmt::format("{} RMS <= {} {} at every point", label, bound, unit);
    c.measured = any ? fmt::format("worst {:.4f} {} ({})", worst, unit, where) : "no pose found";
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
    out.push_back(
        {fmt::format("board found in >= {:.1f} % of the samples", 100 * t.minDetectionRate),
         fmt::format("{:.1f} % ({} of {}; {} timed out; worst point {:.0f} % at {})", 100 * rate,
                     found, samples.size(), timeouts, 100 * worstRate, where),
         rate >= t.minDetectionRate});
  }
  if (t.maxFlipped >= 0) {
    out.push_back({fmt::format("at most {} flipped poses (error > 90 deg)", t.maxFlipped),
                   fmt::format("{} flipped of {} found", flipped, found), flipped <= t.maxFlipped});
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
               "light_x,light_y,light_z,ambient,diffuse,k1,k2,p1,p2,k3,supersamples,seed\n");
  const Realism& re = preset.realism;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Sample& s = samples[i];
    const SampleResult& r = results[i];
    const SampleError e = sampleError(s, r);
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
    std::fprintf(f, "%s,%d,%g,%g,%g,%g,%.2f,%g,%g,%s,%u,%g,%g,%g,%g,%g,%g,%g,%g,%g,%g,%d,%llu\n",
                 preset.profile.c_str(), preset.fastCheck ? 1 : 0, re.sensor.readNoiseSigma,
                 re.sensor.fullWellElectrons, re.sensor.defocusSigmaPx, re.sensor.motionBlurPx,
                 s.motionBlurAngleDeg, re.sensor.exposure, re.sensor.contrast,
                 re.background.c_str(), re.background == "clutter" ? s.clutterSeed : 0,
                 re.lightDirection[0], re.lightDirection[1], re.lightDirection[2], re.ambient,
                 re.diffuse, re.distortion[0], re.distortion[1], re.distortion[2], re.distortion[3],
                 re.distortion[4], re.supersamples, static_cast<unsigned long long>(s.seed));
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
  std::fprintf(f, ",mean_solve_ms\n");
  for (const PointSummary& p : points) {
    std::fprintf(f, "%s,%.6g,%d,%d,%d,%d,%.4f", sweepAxisName(p.axis), p.value, p.samples, p.found,
                 p.timeouts, p.flipped, p.detectionRate());
    for (int a = 0; a < 7; ++a) std::fprintf(f, ",%.6f,%.6f,%.6f", p.rms[a], p.stddev[a], p.max[a]);
    std::fprintf(f, ",%.3f\n", p.meanSolveMs);
  }
  const bool ok = std::fclose(f) == 0;
  if (!ok && error != nullptr) *error = fmt::format("{}: write failed", path);
  return ok;
}

std::string formatSummary(const std::vector<PointSummary>& points) {
  std::string s =
      "| point | n | found | RMS x mm | RMS y mm | RMS z mm | max \\|p\\| mm | RMS roll deg | RMS "
      "pitch deg | RMS yaw deg | max angle deg | flipped | solve ms |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const PointSummary& p : points) {
    const double maxPos = std::max({p.max[0], p.max[1], p.max[2]});
    s += fmt::format(
        "| {} {} | {} | {:.0f} % | {:.4f} | {:.4f} | {:.4f} | {:.4f} | {:.4f} | {:.4f} "
        "| {:.4f} | {:.4f} | {} | {:.1f} |\n",
        sweepAxisName(p.axis), valueText(p.axis, p.value), p.samples, 100 * p.detectionRate(),
        p.rms[0], p.rms[1], p.rms[2], maxPos, p.rms[3], p.rms[4], p.rms[5], p.max[6], p.flipped,
        p.meanSolveMs);
  }
  return s;
}

std::string formatChecks(const std::vector<TargetCheck>& checks) {
  std::string s;
  for (const TargetCheck& c : checks) {
    s += fmt::format("{} {}: {}\n", c.met ? "met   " : "MISSED", c.what, c.measured);
  }
  return s;
}

}  // namespace edgetrack::testbed
