// SPDX-License-Identifier: Apache-2.0
// Test-bed presets: which poses to photograph, how realistically, and the targets to meet.
#include "testbed/preset.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

#include <fmt/format.h>
#include <toml.hpp>

#include "common/toml_reader.h"
#include "tracker/apriltag_table.h"

#include "sim_source/renderer.h"

namespace edgetrack::testbed {
namespace {

// The presets/*.toml files, compiled in by testbed/CMakeLists.txt.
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
                      SweepAxis::kYaw, SweepAxis::kRandom, SweepAxis::kEmpty}) {
    if (s == sweepAxisName(a)) return a;
  }
  r.fail(v, "vary",
         "must be one of repeat, distance, roll, pitch, yaw, random, empty; got \"" + s + "\"");
}

TagFamily familyFromValue(Reader& r, const toml::value& v, const char* key) {
  if (v.is_string()) {
    if (const auto f = tagFamilyFromName(v.as_string().str)) return *f;
  }
  r.fail(v, key, "must be one of tag36h11, tagStandard41h12, tag25h9, tag16h5");
}

void readFamily(Reader& r, const char* key, TagFamily& out) {
  if (const toml::value* v = r.find(key)) out = familyFromValue(r, *v, key);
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
  if (const toml::value* v = top.find("target")) {
    bool ok = false;
    for (TargetType t :
         {TargetType::kBoard, TargetType::kTag, TargetType::kCube, TargetType::kNone}) {
      if (v->is_string() && v->as_string() == targetTypeName(t)) {
        p.target = t;
        ok = true;
      }
    }
    if (!ok) top.fail(*v, "target", "must be \"board\", \"tag\", \"cube\" or \"none\"");
  }
  top.getString("board", p.boardText);
  top.getString("false_board", p.falseBoardText);
  if (!p.falseBoardText.empty()) {
    std::string e;
    if (!BoardSpec::parse(p.falseBoardText, &e))
      top.fail(*top.find("false_board"), "false_board", e);
  }
  top.getBool("sequence", p.sequence);
  if (const toml::value* v = top.find("false_families")) {
    if (!v->is_array() || v->as_array().size() > 4) {
      top.fail(*v, "false_families", "must be a list of 0 to 4 tag family names");
    }
    p.falseFamilies.clear();
    for (const toml::value& f : v->as_array()) {
      p.falseFamilies.push_back(familyFromValue(top, f, "false_families"));
    }
  }
  if (const toml::value* v = top.find("tag")) {
    Reader r(*v, "tag", file);
    readFamily(r, "family", p.tag.family);
    r.getInt("id", p.tag.tagId, 0, 100000);
    r.getDouble("size_m", p.tag.sizeM, 0.001, 10);
    r.getDouble("paper_m", p.tag.paperM, 0, 10);
    r.finish();
    if (p.tag.tagId >= tagFamilyIdCount(p.tag.family)) {
      top.fail(*v, "tag",
               fmt::format("id {} is not in {} (0..{})", p.tag.tagId, tagFamilyName(p.tag.family),
                           tagFamilyIdCount(p.tag.family) - 1));
    }
  }
  if (const toml::value* v = top.find("cube")) {
    Reader r(*v, "cube", file);
    readFamily(r, "family", p.cube.family);
    r.getDouble("edge_m", p.cube.edgeM, 0.001, 10);
    r.getDouble("tag_size_m", p.cube.tagSizeM, 0.001, 10);
    r.getInt("first_id", p.cube.firstId, 0, 100000);
    r.finish();
  }
  if (const toml::value* v = top.find("apriltag")) {
    Reader r(*v, "apriltag", file);
    readAprilTagTable(r, p.apriltag);
  }
  std::string detector = boardDetectorName(p.detector);
  top.getString("detector", detector, {"saddle", "opencv"});
  p.detector = detector == "opencv" ? BoardDetector::kOpenCv : BoardDetector::kSaddle;
  top.getBool("fast_check", p.fastCheck);
  top.getDouble("centred_profiles_below_px", p.centredProfilesBelowPx, 0.0, 10000.0);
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
    // A cube is seen from every side: its turns may run through 360 degrees.
    const double lo = angle ? -360 : 0.01;
    const double hi = angle ? 360 : 100;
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
    if (const toml::value* v = r.find("scene")) {
      if (!v->is_string() ||
          (v->as_string() != "blank" && v->as_string() != "noise" && v->as_string() != "clutter")) {
        r.fail(*v, "scene", "must be \"blank\", \"noise\" or \"clutter\"");
      }
      b.scene = v->as_string();
    }
    r.getDouble("noise_sigma", b.noiseSigma, 0, 64);
    if (b.vary == SweepAxis::kDistance && (b.from <= 0 || b.to <= 0)) {
      r.fail(s, "from", "distances must be > 0 (set from and to)");
    }
    if ((b.vary == SweepAxis::kPitch || b.vary == SweepAxis::kYaw) &&
        (std::abs(b.from) > 89 || std::abs(b.to) > 89) && p.target != TargetType::kCube) {
      r.fail(s, "from", "pitch and yaw must lie within +-89 degrees (only a cube turns further)");
    }
    if (angle && p.target != TargetType::kCube &&
        (std::abs(b.from) > 180 || std::abs(b.to) > 180)) {
      r.fail(s, "from", "angles must lie within +-180 degrees (only a cube turns further)");
    }
    if ((b.vary == SweepAxis::kEmpty) != (p.target == TargetType::kNone)) {
      r.fail(s, "vary", "\"empty\" blocks go with target = \"none\", and only they do");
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
    r.getDouble("max_rms_position_mm", x.maxRmsPositionMm, 0, 1e6);
    r.getDouble("position_limit_distance_m", x.positionLimitDistanceM, 0, 1e6);
    r.getDouble("max_error_mm", x.maxErrorMm, 0, 1e6);
    r.getDouble("max_error_deg", x.maxErrorDeg, 0, 360);
    r.getDouble("flip_angle_deg", x.flipAngleDeg, 0.1, 180);
    r.getInt("max_lost", x.maxLost, 0, 1000000000);
    r.getInt("max_false_detections", x.maxFalseDetections, 0, 1000000000);
    r.getInt("max_false_boards", x.maxFalseBoards, 0, 1000000000);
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
  p.apriltag.family = p.target == TargetType::kCube ? p.cube.family : p.tag.family;
  // Every sample is a still image that waits for its own detection: the real-time keys of the
  // shared [apriltag] schema (detect_budget_ms, max_cpu_share) are the daemon's.
  p.apriltag.detectBudgetMs = 0;
  p.apriltag.maxCpuShare = 0;
  if (const std::string e = p.apriltag.validate(); !e.empty()) top.fail(root, "apriltag", e);
  if (p.target == TargetType::kCube) {
    if (const std::string e = validateLayout(presetCubeLayout(p)); !e.empty()) {
      top.fail(root, "cube", e);
    }
  }
  if (p.target == TargetType::kTag) {
    if (const char* e = aprilTagProblem(presetTagPattern(p))) top.fail(root, "tag", e);
  }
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
    case SweepAxis::kEmpty:
      return "empty";
  }
  return "?";
}

const char* targetTypeName(TargetType type) {
  switch (type) {
    case TargetType::kBoard:
      return "board";
    case TargetType::kTag:
      return "tag";
    case TargetType::kCube:
      return "cube";
    case TargetType::kNone:
      return "none";
  }
  return "?";
}

TagLayout presetCubeLayout(const Preset& preset) {
  const CubeSpec& c = preset.cube;
  return cubeLayout("cube", c.family, c.edgeM, c.tagSizeM, c.firstId);
}

AprilTagPattern presetTagPattern(const Preset& preset) {
  AprilTagPattern t;
  t.family = preset.tag.family;
  t.tagId = preset.tag.tagId;
  t.sizeM = preset.tag.sizeM;
  // The family's printed square has one cell of white; a sheet usually has more.
  t.paperM = preset.tag.paperM > 0 ? preset.tag.paperM
                                   : 1.2 * tagFamilyPrintedRatio(preset.tag.family) * t.sizeM;
  return t;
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
  std::string text;
  if (!readTextFile(path, &text, error)) return std::nullopt;
  return parsePreset(text, path, error);
}

std::optional<Preset> parsePreset(const std::string& text, const std::string& name,
                                  std::string* error) {
  return parseTomlText(text, name, error,
                       [&](const toml::value& root) { return readPreset(root, name); });
}

CameraModel presetCamera(const Preset& preset) {
  CameraModel c = CameraModel::fromVerticalFov(1920, 1080, 60.0);
  c.distortion = preset.realism.distortion;
  return c;
}

bool overridePositions(Preset& preset, int x, int y) {
  if (x < 1 || y < 1 || x > 100 || y > 100) return false;
  for (SweepBlock& b : preset.blocks) {
    if (b.vary == SweepAxis::kRandom || b.vary == SweepAxis::kEmpty) continue;
    b.positionsX = x;
    b.positionsY = y;
  }
  return true;
}

std::vector<Sample> expandPreset(const Preset& preset, const CameraModel& camera,
                                 const BoardSpec& board) {
  // What must stay in view: the outline of the target (target frame) around its centre.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> outline;
  if (preset.target == TargetType::kBoard) {
    CheckerboardPattern pattern;
    pattern.squaresX = board.innerCornersX + 1;
    pattern.squaresY = board.innerCornersY + 1;
    pattern.squareSizeM = board.squareSizeM;
    pattern.marginM = board.squareSizeM;
    centre = checkerboardCentreM(pattern);
    const double x0 = -board.squareSizeM - pattern.marginM;
    const double x1 = (pattern.squaresX - 1) * board.squareSizeM + pattern.marginM;
    const double y1 = (pattern.squaresY - 1) * board.squareSizeM + pattern.marginM;
    for (double x : {x0, x1}) {
      for (double y : {x0, y1}) outline.emplace_back(x, y, 0);
    }
  } else if (preset.target == TargetType::kTag) {
    const double h = presetTagPattern(preset).paperM / 2;
    for (double x : {-h, h}) {
      for (double y : {-h, h}) outline.emplace_back(x, y, 0);
    }
  } else {
    const double h = preset.cube.edgeM / 2;
    for (double x : {-h, h}) {
      for (double y : {-h, h}) {
        for (double z : {-h, h}) outline.emplace_back(x, y, z);
      }
    }
  }
  double halfDiag = 0;
  for (const Eigen::Vector3d& p : outline) halfDiag = std::max(halfDiag, (p - centre).norm());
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
    const auto inside = [&](double u, double v) {
      const Eigen::Vector3d c((u - camera.cx) / camera.fx * d, (v - camera.cy) / camera.fy * d, d);
      for (const Eigen::Vector3d& o : outline) {
        const Eigen::Vector3d p = q * (o - centre) + c;
        if (!(p.z() > 0)) return false;
        const double pu = camera.fx * p.x() / p.z() + camera.cx;
        const double pv = camera.fy * p.y() / p.z() + camera.cy;
        if (pu < 4 || pv < 4 || pu > camera.width - 5 || pv > camera.height - 5) return false;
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
    if (preset.target == TargetType::kBoard || preset.target == TargetType::kTag) {
      const double c = (q * Eigen::Vector3d::UnitZ()).dot(centreCam.normalized());
      s.viewAngleDeg = std::acos(std::clamp(c, -1.0, 1.0)) / kDeg;
    }
    s.seed = mix(preset.seed * 0x9e3779b97f4a7c15ull + s.index + 1);
    const Realism& r = preset.realism;
    s.motionBlurAngleDeg = r.motionBlurRandomAngle ? 180.0 * unit(mix(s.seed ^ 0xabcdefull))
                                                   : r.sensor.motionBlurAngleDeg;
    s.clutterSeed = static_cast<uint32_t>(mix(s.seed ^ 0x5151ull) % (1u << 24));
    s.greyLevel = 0.1 + 0.8 * unit(mix(s.seed ^ 0x6161ull));
    s.lane = static_cast<uint32_t>(out.size());
    s.laneStart = true;
    out.push_back(s);
  };
  for (const SweepBlock& b : preset.blocks) {
    if (b.vary == SweepAxis::kEmpty) {
      // No target; the value names the scene so that each kind is one point of the summary.
      const double value = b.scene == "blank" ? 0 : b.scene == "noise" ? 1 : 2;
      for (int k = 0; k < b.steps; ++k) add(b.vary, value, 0, 0, 0, 0, camera.cx, camera.cy);
      continue;
    }
    if (preset.sequence && b.vary != SweepAxis::kRandom) {
      // One continuous sequence per screen position: the position is the outer loop.
      double ulo = camera.cx, uhi = camera.cx, vlo = camera.cy, vhi = camera.cy;
      double tilt = 0;
      for (int k = 0; k < b.steps; ++k) {
        const double value = b.steps == 1 ? b.from : b.from + (b.to - b.from) * k / (b.steps - 1);
        if (b.vary == SweepAxis::kPitch || b.vary == SweepAxis::kYaw) {
          tilt = std::max(tilt, std::min(89.0, std::abs(value)));
        }
      }
      tilt = std::max({tilt, std::abs(b.pitchDeg), std::abs(b.yawDeg)});
      range(b.distanceM, tilt, true, ulo, uhi);
      range(b.distanceM, tilt, false, vlo, vhi);
      for (int j = 0; j < b.positionsY; ++j) {
        for (int i = 0; i < b.positionsX; ++i) {
          const double u =
              b.positionsX == 1 ? camera.cx : ulo + (uhi - ulo) * i / (b.positionsX - 1);
          const double v =
              b.positionsY == 1 ? camera.cy : vlo + (vhi - vlo) * j / (b.positionsY - 1);
          const auto lane = static_cast<uint32_t>(out.size());  // its first sample's index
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
            add(b.vary, value, d, roll, pitch, yaw, u, v);
            out.back().lane = lane;
            out.back().laneStart = k == 0;
          }
        }
      }
      continue;
    }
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
