// SPDX-License-Identifier: Apache-2.0
// Test-bed presets: which poses to photograph, how realistically, and the targets to meet.
#include "apps/testbed/preset.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

#include <fmt/format.h>
#include <toml.hpp>

#include "apps/common/toml_reader.h"

#include "sim_source/renderer.h"

namespace edgetrack::testbed {
namespace {

// The presets/*.toml files, compiled in by apps/testbed/CMakeLists.txt.
const std::pair<const char*, const char*> kBuiltin[] = {
#include "builtin_presets.inc"
};

constexpr double kDeg = std::numbers::pi / 180.0;

using Reader = TomlTableReader;

void readRealism(Reader& r, Realism& x) {
  r.getDouble("read_noise_sigma", x.sensor.readNoiseSigma, 0, 64);
  r.getDouble("full_well_electrons", x.sensor.fullWellElectrons, 0, 1e9);
  r.getDouble("defocus_sigma_px", x.sensor.defocusSigmaPx, 0, 20);
  r.getDouble("motion_blur_px", x.sensor.motionBlurPx, 0, 100);
  r.getDouble("motion_blur_angle_deg", x.sensor.motionBlurAngleDeg, -360, 360);
  r.getBool("motion_blur_random_angle", x.motionBlurRandomAngle);
  r.getDouble("exposure", x.sensor.exposure, 0.01, 10);
  r.getDouble("contrast", x.sensor.contrast, 0.01, 10);
  r.getArray("distortion", x.distortion, -10, 10);
  if (const toml::value* v = r.find("background")) {
    if (!v->is_string() ||
        (v->as_string() != "flat" && v->as_string() != "sky" && v->as_string() != "clutter")) {
      r.fail(*v, "background", "must be \"flat\", \"sky\" or \"clutter\"");
    }
    x.background = v->as_string();
  }
  r.getArray("light_direction", x.lightDirection, -1e3, 1e3);
  r.getDouble("ambient", x.ambient, 0, 10);
  r.getDouble("diffuse", x.diffuse, 0, 10);
  r.getInt("supersamples", x.supersamples, 1, 8);
  r.finish();
}

SweepAxis axisFromName(Reader& r, const toml::value& v) {
  if (!v.is_string()) r.fail(v, "vary", "must be a string");
  const std::string& s = v.as_string();
  for (SweepAxis a : {SweepAxis::kRepeat, SweepAxis::kDistance, SweepAxis::kRoll, SweepAxis::kPitch,
                      SweepAxis::kYaw, SweepAxis::kRandom}) {
    if (s == sweepAxisName(a)) return a;
  }
  r.fail(v, "vary", "must be one of repeat, distance, roll, pitch, yaw, random; got \"" + s + "\"");
}

Preset readPreset(const toml::value& root, const std::string& file) {
  Preset p;
  Reader top(root, "", file);
  top.getString("name", p.name);
  top.getString("description", p.description);
  if (const toml::value* v = top.find("profile")) {
    if (!v->is_string() || !isProfileName(v->as_string())) {
      top.fail(*v, "profile", "must be \"clean\" or \"realistic\"");
    }
    p.profile = v->as_string();
  }
  p.realism = realismProfile(p.profile);
  top.getString("board", p.boardText);
  top.getBool("fast_check", p.fastCheck);
  top.getDouble("solve_timeout_s", p.solveTimeoutS, 0.1, 3600);
  if (const toml::value* v = top.find("seed")) {
    if (!v->is_integer() || v->as_integer() < 0) top.fail(*v, "seed", "must be an integer >= 0");
    p.seed = static_cast<uint64_t>(v->as_integer());
  }
  const toml::value* sweeps = top.find("sweep");
  if (sweeps == nullptr || !sweeps->is_array() || sweeps->as_array().empty()) {
    top.fail(sweeps != nullptr ? *sweeps : root, "sweep",
             "at least one [[sweep]] block is required");
  }
  int k = 0;
  for (const toml::value& s : sweeps->as_array()) {
    Reader r(s, fmt::format("sweep[{}]", k++), file);
    SweepBlock b;
    const toml::value* vary = r.find("vary");
    if (vary == nullptr) r.fail(s, "vary", "is required");
    b.vary = axisFromName(r, *vary);
    const bool angle =
        b.vary == SweepAxis::kRoll || b.vary == SweepAxis::kPitch || b.vary == SweepAxis::kYaw;
    const double lo = angle ? -180 : 0.01;
    const double hi = angle ? 180 : 100;
    r.getDouble("from", b.from, lo, hi);
    r.getDouble("to", b.to, lo, hi);
    r.getInt("steps", b.steps, 1, 1000000);
    r.getDouble("distance_m", b.distanceM, 0.01, 100);
    r.getDouble("roll_deg", b.rollDeg, -180, 180);
    r.getDouble("pitch_deg", b.pitchDeg, -89, 89);
    r.getDouble("yaw_deg", b.yawDeg, -89, 89);
    std::array<double, 2> positions{1, 1};
    r.getArray("positions", positions, 1, 100);
    b.positionsX = static_cast<int>(positions[0]);
    b.positionsY = static_cast<int>(positions[1]);
    r.getArray("distance_range_m", b.distanceRangeM, 0.01, 100);
    r.getArray("roll_range_deg", b.rollRangeDeg, -180, 180);
    r.getArray("pitch_range_deg", b.pitchRangeDeg, -89, 89);
    r.getArray("yaw_range_deg", b.yawRangeDeg, -89, 89);
    if (b.vary == SweepAxis::kDistance && (b.from <= 0 || b.to <= 0)) {
      r.fail(s, "from", "distances must be > 0 (set from and to)");
    }
    if ((b.vary == SweepAxis::kPitch || b.vary == SweepAxis::kYaw) &&
        (std::abs(b.from) > 89 || std::abs(b.to) > 89)) {
      r.fail(s, "from", "pitch and yaw must lie within +-89 degrees");
    }
    r.finish();
    p.blocks.push_back(b);
  }
  if (const toml::value* t = top.find("targets")) {
    Reader r(*t, "targets", file);
    Targets& x = p.targets;
    r.getDouble("max_rms_x_mm", x.maxRmsXMm, 0, 1e6);
    r.getDouble("max_rms_y_mm", x.maxRmsYMm, 0, 1e6);
    r.getDouble("max_rms_z_mm", x.maxRmsZMm, 0, 1e6);
    r.getDouble("max_rms_angle_deg", x.maxRmsAngleDeg, 0, 360);
    r.getDouble("angle_limit_deg", x.angleLimitDeg, 0, 180);
    r.getDouble("min_detection_rate", x.minDetectionRate, 0, 1);
    r.getInt("max_flipped", x.maxFlipped, 0, 1000000000);
    r.getDouble("max_repeat_spread_mm", x.maxRepeatSpreadMm, 0, 1e6);
    r.finish();
  }
  if (const toml::value* v = top.find("realism")) {
    Reader r(*v, "realism", file);
    readRealism(r, p.realism);
  }
  top.finish();
  if (p.name.empty()) top.fail(root, "name", "is required");
  std::string error;
  if (!BoardSpec::parse(p.boardText, &error)) top.fail(root, "board", error);
  if (const std::string e = p.realism.sensor.validate(); !e.empty()) {
    top.fail(root, "realism", e);
  }
  return p;
}

uint64_t mix(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

double unit(uint64_t h) { return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0); }

}  // namespace

const char* sweepAxisName(SweepAxis axis) {
  switch (axis) {
    case SweepAxis::kRepeat:
      return "repeat";
    case SweepAxis::kDistance:
      return "distance";
    case SweepAxis::kRoll:
      return "roll";
    case SweepAxis::kPitch:
      return "pitch";
    case SweepAxis::kYaw:
      return "yaw";
    case SweepAxis::kRandom:
      return "random";
  }
  return "?";
}

bool isProfileName(const std::string& profile) {
  return profile == "clean" || profile == "realistic";
}

Realism realismProfile(const std::string& profile) {
  Realism r;
  if (profile != "realistic") return r;
  // A cheap 1080p USB camera, indoors: ~2 grey levels of read noise and a 4000 e- full well
  // (shot noise ~2.8 grey levels at mid grey, so SNR ~ 35 there), a fixed-focus lens a little
  // soft (sigma 0.7 px) with moderate barrel distortion, 1.5 px of motion during the exposure in
  // any direction, exposure and contrast a little off, a cluttered background, the light from
  // the upper left.
  r.sensor.readNoiseSigma = 2.0;
  r.sensor.fullWellElectrons = 4000;
  r.sensor.defocusSigmaPx = 0.7;
  r.sensor.motionBlurPx = 1.5;
  r.motionBlurRandomAngle = true;
  r.sensor.exposure = 0.9;
  r.sensor.contrast = 0.85;
  r.distortion = {-0.12, 0.02, 0.0005, -0.0003, 0.0};
  r.background = "clutter";
  r.lightDirection = {0.35, 0.45, 1.0};
  r.ambient = 0.35;
  r.diffuse = 0.65;
  return r;
}

std::vector<std::string> builtinPresetNames() {
  std::vector<std::string> names;
  for (const auto& [name, text] : kBuiltin) names.emplace_back(name);
  return names;
}

std::optional<Preset> builtinPreset(const std::string& name, std::string* error) {
  for (const auto& [n, text] : kBuiltin) {
    if (name == n) return parsePreset(text, fmt::format("presets/{}.toml", n), error);
  }
  if (error != nullptr) {
    std::string list;
    for (const auto& n : builtinPresetNames()) list += (list.empty() ? "" : ", ") + n;
    *error = fmt::format("no built-in preset \"{}\" (there are: {})", name, list);
  }
  return std::nullopt;
}

std::optional<Preset> loadPresetFile(const std::string& path, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    if (error != nullptr) *error = fmt::format("{}: cannot read the preset file", path);
    return std::nullopt;
  }
  std::stringstream text;
  text << in.rdbuf();
  return parsePreset(text.str(), path, error);
}

std::optional<Preset> parsePreset(const std::string& text, const std::string& name,
                                  std::string* error) {
  try {
    std::istringstream in(text);
    const toml::value root = toml::parse(in, name);
    return readPreset(root, name);
  } catch (const TomlError& e) {
    if (error != nullptr) *error = e.message;
  } catch (const std::exception& e) {
    if (error != nullptr) *error = e.what();
  }
  return std::nullopt;
}

CameraModel presetCamera(const Preset& preset) {
  CameraModel c = CameraModel::fromVerticalFov(1920, 1080, 60.0);
  c.distortion = preset.realism.distortion;
  return c;
}

std::vector<Sample> expandPreset(const Preset& preset, const CameraModel& camera,
                                 const BoardSpec& board) {
  CheckerboardPattern pattern;
  pattern.squaresX = board.innerCornersX + 1;
  pattern.squaresY = board.innerCornersY + 1;
  pattern.squareSizeM = board.squareSizeM;
  pattern.marginM = board.squareSizeM;
  const Eigen::Vector3d centre = checkerboardCentreM(pattern);
  const double halfDiag =
      0.5 * std::hypot(pattern.squaresX * board.squareSizeM + 2 * pattern.marginM,
                       pattern.squaresY * board.squareSizeM + 2 * pattern.marginM);
  std::vector<Sample> out;
  // How far from the image border the board's centre must stay for the whole board to be seen;
  // the near side of a tilted board grows with perspective. Distortion pulls points inwards.
  const auto range = [&](double d, double tiltDeg, bool horizontal, double& lo, double& hi) {
    const double near = d - halfDiag * std::sin(std::min(std::abs(tiltDeg), 89.0) * kDeg);
    const double f = horizontal ? camera.fx : camera.fy;
    const double c = horizontal ? camera.cx : camera.cy;
    const double size = horizontal ? camera.width : camera.height;
    const double extent = near > 0 ? halfDiag / near * f + 8 : 1e9;
    lo = extent;
    hi = size - 1 - extent;
    if (lo > hi) lo = hi = c;
  };
  // A tilted board's near side, off the axis, is magnified and pushed outwards by perspective, so
  // the estimate above can leave a corner outside: shrink the range until the board's outline
  // projects inside at every extreme of the grid.
  const auto fit = [&](double d, double roll, double pitch, double yaw, double& ulo, double& uhi,
                       double& vlo, double& vhi) {
    const Eigen::Quaterniond q =
        orientationFromRollPitchYaw({roll * kDeg, pitch * kDeg, yaw * kDeg});
    const double x0 = -board.squareSizeM - pattern.marginM;
    const double y0 = x0;
    const double x1 = (pattern.squaresX - 1) * board.squareSizeM + pattern.marginM;
    const double y1 = (pattern.squaresY - 1) * board.squareSizeM + pattern.marginM;
    const auto inside = [&](double u, double v) {
      const Eigen::Vector3d c((u - camera.cx) / camera.fx * d, (v - camera.cy) / camera.fy * d, d);
      for (double x : {x0, x1}) {
        for (double y : {y0, y1}) {
          const Eigen::Vector3d p = q * (Eigen::Vector3d(x, y, 0) - centre) + c;
          if (!(p.z() > 0)) return false;
          const double pu = camera.fx * p.x() / p.z() + camera.cx;
          const double pv = camera.fy * p.y() / p.z() + camera.cy;
          if (pu < 4 || pv < 4 || pu > camera.width - 5 || pv > camera.height - 5) return false;
        }
      }
      return true;
    };
    for (int k = 0; k < 400; ++k) {
      if (inside(ulo, vlo) && inside(ulo, vhi) && inside(uhi, vlo) && inside(uhi, vhi)) return;
      ulo = std::min(ulo + 4, camera.cx);
      uhi = std::max(uhi - 4, camera.cx);
      vlo = std::min(vlo + 4, camera.cy);
      vhi = std::max(vhi - 4, camera.cy);
    }
  };
  const auto add = [&](SweepAxis varied, double value, double d, double roll, double pitch,
                       double yaw, double u, double v) {
    Sample s;
    s.index = static_cast<uint32_t>(out.size());
    s.varied = varied;
    s.value = value;
    s.distanceM = d;
    s.uPx = u;
    s.vPx = v;
    s.rollDeg = roll;
    s.pitchDeg = pitch;
    s.yawDeg = yaw;
    const Eigen::Quaterniond q =
        orientationFromRollPitchYaw({roll * kDeg, pitch * kDeg, yaw * kDeg});
    const Eigen::Vector3d centreCam((u - camera.cx) / camera.fx * d,
                                    (v - camera.cy) / camera.fy * d, d);
    s.truth.orientation = q;
    s.truth.positionM = centreCam - q * centre;
    s.seed = mix(preset.seed * 0x9e3779b97f4a7c15ull + s.index + 1);
    const Realism& r = preset.realism;
    s.motionBlurAngleDeg = r.motionBlurRandomAngle ? 180.0 * unit(mix(s.seed ^ 0xabcdefull))
                                                   : r.sensor.motionBlurAngleDeg;
    s.clutterSeed = static_cast<uint32_t>(mix(s.seed ^ 0x5151ull) % (1u << 24));
    out.push_back(s);
  };
  for (const SweepBlock& b : preset.blocks) {
    if (b.vary == SweepAxis::kRandom) {
      uint64_t h = mix(preset.seed ^ 0x7777ull);
      const auto draw = [&](const std::array<double, 2>& r) {
        h = mix(h + 0x9e3779b97f4a7c15ull);
        return r[0] + (r[1] - r[0]) * unit(h);
      };
      for (int k = 0; k < b.steps; ++k) {
        const double d = draw(b.distanceRangeM);
        const double roll = draw(b.rollRangeDeg);
        const double pitch = draw(b.pitchRangeDeg);
        const double yaw = draw(b.yawRangeDeg);
        double ulo, uhi, vlo, vhi;
        range(d, std::max(std::abs(pitch), std::abs(yaw)), true, ulo, uhi);
        range(d, std::max(std::abs(pitch), std::abs(yaw)), false, vlo, vhi);
        fit(d, roll, pitch, yaw, ulo, uhi, vlo, vhi);
        const double u = ulo + (uhi - ulo) * unit(h = mix(h + 1));
        const double v = vlo + (vhi - vlo) * unit(h = mix(h + 2));
        add(b.vary, k, d, roll, pitch, yaw, u, v);
      }
      continue;
    }
    for (int k = 0; k < b.steps; ++k) {
      const double value =
          b.vary == SweepAxis::kRepeat
              ? k
              : (b.steps == 1 ? b.from : b.from + (b.to - b.from) * k / (b.steps - 1));
      double d = b.distanceM, roll = b.rollDeg, pitch = b.pitchDeg, yaw = b.yawDeg;
      if (b.vary == SweepAxis::kDistance) d = value;
      if (b.vary == SweepAxis::kRoll) roll = value;
      if (b.vary == SweepAxis::kPitch) pitch = value;
      if (b.vary == SweepAxis::kYaw) yaw = value;
      const double tilt = std::max(std::abs(pitch), std::abs(yaw));
      double ulo, uhi, vlo, vhi;
      range(d, tilt, true, ulo, uhi);
      range(d, tilt, false, vlo, vhi);
      fit(d, roll, pitch, yaw, ulo, uhi, vlo, vhi);
      for (int j = 0; j < b.positionsY; ++j) {
        for (int i = 0; i < b.positionsX; ++i) {
          const double u =
              b.positionsX == 1 ? camera.cx : ulo + (uhi - ulo) * i / (b.positionsX - 1);
          const double v =
              b.positionsY == 1 ? camera.cy : vlo + (vhi - vlo) * j / (b.positionsY - 1);
          add(b.vary, value, d, roll, pitch, yaw, u, v);
        }
      }
    }
  }
  return out;
}

}  // namespace edgetrack::testbed
