// SPDX-License-Identifier: Apache-2.0
// The daemon's configuration file: its schema, its defaults and its validation.
#include "apps/common/config.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml.hpp>

#include "apps/common/tag_layout_file.h"
#include "common/toml_reader.h"
#include "fusion/extrinsics.h"

#include "tracker/apriltag_table.h"
#include "tracker/board.h"
#include "transport/lcm_url.h"

namespace edgetrack {
namespace {

using TableReader = TomlTableReader;

// The tracker's and the status message's capacity (kMaxTargets, lcmt_status.MAX_TARGETS).
constexpr std::size_t kMaxConfigTargets = 16;
// LCM_MAX_CHANNEL_NAME_LENGTH in lcm.h.
constexpr std::size_t kMaxLcmChannelBytes = 63;

void readSim(TableReader& r, const std::string& file, int cameraId, SimSourceConfig& s) {
  r.getInt("width", s.width, 16, 16384);
  r.getInt("height", s.height, 16, 16384);
  r.getDouble("vertical_fov_deg", s.verticalFovDeg, 1.0, 170.0);
  r.getDouble("fps", s.fps, 0.0, 100000.0, true);
  r.getBool("realtime", s.realtime);
  r.getString("motion", s.motion, {"scripted", "static"});
  r.getDouble("distance_m", s.distanceM, 0.0, 100.0);
  r.getDouble("depth_amplitude_m", s.depthAmplitudeM, 0.0, 100.0);
  r.getDouble("lateral_amplitude_m", s.lateralAmplitudeM, 0.0, 10.0);
  r.getDouble("max_tilt_deg", s.maxTiltDeg, 0.0, 89.0);
  r.getDouble("max_roll_deg", s.maxRollDeg, 0.0, 180.0);
  r.getDouble("period_s", s.periodS, 0.0, 1e6, true);
  r.getDouble("roll_deg", s.rollDeg, -180.0, 180.0);
  r.getDouble("pitch_deg", s.pitchDeg, -89.0, 89.0);
  r.getDouble("yaw_deg", s.yawDeg, -89.0, 89.0);
  r.getDouble("offset_x_m", s.offsetXM, -100.0, 100.0);
  r.getDouble("offset_y_m", s.offsetYM, -100.0, 100.0);
  r.getInt("frames", s.frames, 0, INT64_MAX);
  r.getString("background", s.background, {"sky", "flat"});
  r.getString("time_base", s.timeBase, {"start", "monotonic"});
  r.getDouble("clock_offset_ms", s.clockOffsetMs, -1e9, 1e9);
  r.getString("extrinsics", s.extrinsicsPath);
  if (const toml::value* v = r.find("extrinsics")) {
    if (s.extrinsicsPath.empty()) r.fail(*v, "extrinsics", "must not be empty");
    if (std::filesystem::path(s.extrinsicsPath).is_relative()) {
      s.extrinsicsPath = (std::filesystem::path(file).parent_path() / s.extrinsicsPath)
                             .lexically_normal()
                             .string();
    }
    std::string error;
    const std::optional<Extrinsics> e = loadExtrinsicsFile(s.extrinsicsPath, &error);
    if (!e) r.fail(*v, "extrinsics", error);
    // The same file is the fuser's: one naming another camera is a copy-paste slip.
    if (e->cameraId != cameraId) {
      r.fail(*v, "extrinsics",
             fmt::format("{} is camera {}'s, but [daemon] camera_id is {}", s.extrinsicsPath,
                         e->cameraId, cameraId));
    }
    s.worldFromCamera = e->worldFromCamera;
  }
  // In a camera's frame a path through its centre cannot be seen; in a world it is the origin.
  if (const toml::value* v = r.find("distance_m"); v && s.distanceM <= 0 && !s.worldFromCamera) {
    r.fail(*v, "distance_m", "must be > 0 (0 only with extrinsics: the world's origin)");
  }
  r.finish();
}

void readV4l2(TableReader& r, const toml::value& at, V4l2Settings& v) {
  if (r.find("device") == nullptr) r.fail(at, "device", "is required (e.g. \"/dev/video0\")");
  r.getString("device", v.device);
  if (v.device.empty()) r.fail(*r.find("device"), "device", "must not be empty");
  r.getInt("width", v.width, 16, 16384);
  r.getInt("height", v.height, 16, 16384);
  r.getDouble("fps", v.fps, 0.0, 10000.0, true);
  r.getString("pixel_format", v.pixelFormat, {"GREY", "YUYV", "MJPG"});
  if (v.pixelFormat == "YUYV" && v.width % 2 != 0) {
    r.fail(*r.find("width"), "width", fmt::format("YUYV needs an even width, got {}", v.width));
  }
  r.getInt("buffers", v.buffers, 2, 32);
  r.getInt("input", v.input, -1, 255);
  r.getInt("exposure_us", v.exposureUs, 1, 10'000'000);
  r.getInt("gain", v.gain, 0, INT32_MAX);
  r.getInt("stall_timeout_ms", v.stallTimeoutMs, 0, 60'000);
  if (const toml::value* ctrls = r.find("controls")) {
    if (!ctrls->is_table()) r.fail(*ctrls, "controls", "must be a table of name = integer");
    for (const auto& [name, value] : ctrls->as_table()) {
      V4l2Settings::Control ctl;
      ctl.name = name;
      if (value.is_boolean()) {
        ctl.value = value.as_boolean() ? 1 : 0;
      } else if (value.is_integer()) {
        ctl.value = r.integer(value, "controls." + name);
      } else {
        r.fail(value, "controls." + name, "must be an integer or true/false");
      }
      v.controls.push_back(std::move(ctl));
    }
    // TOML tables have no order: switches to manual mode ("..._auto", "..._automatic") go first so
    // that the manual values after them are accepted, the rest by name, for a stable order.
    std::sort(v.controls.begin(), v.controls.end(),
              [](const auto& a, const auto& b) { return a.name < b.name; });
    std::stable_partition(v.controls.begin(), v.controls.end(), [](const auto& ctl) {
      return ctl.name.find("auto") != std::string::npos;
    });
  }
  r.finish();
}

void readLibcamera(TableReader& r, LibcameraSettings& l) {
  r.getString("camera_id", l.cameraId);
  r.getInt("width", l.width, 16, 16384);
  r.getInt("height", l.height, 16, 16384);
  r.getString("pixel_format", l.pixelFormat, {"GREY", "YUYV", "NV12"});
  r.getInt("buffers", l.buffers, 2, 32);
  r.finish();
}

// A TOML basic string: quotes and backslashes escaped.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

void readCheckerboard(TableReader& r, const toml::value& at, TargetConfig& t) {
  if (const toml::value* ic = r.find("inner_corners")) {
    if (!ic->is_array() || ic->as_array().size() != 2 || !ic->as_array()[0].is_integer() ||
        !ic->as_array()[1].is_integer()) {
      r.fail(*ic, "inner_corners", "must be two integers, [columns, rows], e.g. [9, 6]");
    }
    // Range-checked before narrowing: 2^32 + 9 must not become 9.
    const int64_t x = r.integer(ic->as_array()[0], "inner_corners");
    const int64_t y = r.integer(ic->as_array()[1], "inner_corners");
    for (const int64_t n : {x, y}) {
      if (n < INT32_MIN || n > INT32_MAX) {
        r.fail(*ic, "inner_corners", fmt::format("{} inner corners is out of range", n));
      }
    }
    t.innerCornersX = static_cast<int>(x);
    t.innerCornersY = static_cast<int>(y);
  }
  r.getDouble("square_size_m", t.squareSizeM, 0.0, 10.0, true);
  r.getDouble("margin_m", t.marginM, 0.0, 10.0);
  std::string detector = boardDetectorName(t.detector);
  r.getString("detector", detector, {"saddle", "opencv"});
  t.detector = detector == "opencv" ? BoardDetector::kOpenCv : BoardDetector::kSaddle;
  r.getBool("fast_check", t.fastCheck);
  r.getDouble("centred_profiles_below_px", t.centredProfilesBelowPx, 0.0, 10000.0);
  // The board's x axis runs along its longer side whichever way round the user wrote it.
  if (t.innerCornersY > t.innerCornersX) std::swap(t.innerCornersX, t.innerCornersY);
  BoardSpec spec{t.innerCornersX, t.innerCornersY, t.squareSizeM};
  if (const std::string e = spec.validate(); !e.empty()) {
    r.fail(r.find("inner_corners") ? *r.find("inner_corners") : at, "inner_corners", e);
  }
}

// kind = "apriltag": returns the last tag id of the range (tag_id alone: the same as the first).
int readAprilTag(TableReader& r, const toml::value& at, TargetConfig& t) {
  std::string family = tagFamilyName(t.family);
  r.getString("family", family, {"tag36h11", "tagStandard41h12", "tag25h9", "tag16h5"});
  t.family = *tagFamilyFromName(family);
  const int maxId = tagFamilyIdCount(t.family) - 1;
  const toml::value* one = r.find("tag_id");
  const toml::value* range = r.find("tag_ids");
  if ((one == nullptr) == (range == nullptr)) {
    r.fail(at, "tag_id", "an apriltag target needs tag_id = N or tag_ids = [first, last]");
  }
  int last = 0;
  if (one != nullptr) {
    r.getInt("tag_id", t.tagId, 0, maxId);
    last = t.tagId;
  } else {
    if (!range->is_array() || range->as_array().size() != 2 || !range->as_array()[0].is_integer() ||
        !range->as_array()[1].is_integer()) {
      r.fail(*range, "tag_ids", "must be two integers, [first, last], e.g. [0, 5]");
    }
    const int64_t first = r.integer(range->as_array()[0], "tag_ids");
    const int64_t end = r.integer(range->as_array()[1], "tag_ids");
    if (first < 0 || end > maxId || end < first) {
      r.fail(*range, "tag_ids",
             fmt::format("must satisfy 0 <= first <= last <= {} ({} ids), got [{}, {}]", maxId,
                         family, first, end));
    }
    t.tagId = static_cast<int>(first);
    last = static_cast<int>(end);
  }
  if (r.find("size_m") == nullptr) {
    r.fail(at, "size_m", "is required: the edge of the tag's black square, in metres");
  }
  r.getDouble("size_m", t.tagSizeM, 0.0, 10.0, true);
  t.paperM = t.tagSizeM * tagFamilyPrintedRatio(t.family);
  r.getDouble("paper_m", t.paperM, t.tagSizeM, 10.0);
  return last;
}

void readBundle(TableReader& r, const toml::value& at, const std::string& file, TargetConfig& t) {
  if (r.find("layout") == nullptr) {
    r.fail(at, "layout", "is required: the tagged object's layout file (e.g. \"cube50.toml\")");
  }
  r.getString("layout", t.layoutPath);
  if (std::filesystem::path(t.layoutPath).is_relative()) {
    t.layoutPath =
        (std::filesystem::path(file).parent_path() / t.layoutPath).lexically_normal().string();
  }
  std::string error;
  auto layout = loadTagLayout(t.layoutPath, &error);
  if (!layout) r.fail(*r.find("layout"), "layout", error);
  t.layout = std::move(*layout);
}

// One [[target]] table; an apriltag range comes back as one target per tag id.
std::vector<TargetConfig> readTarget(TableReader& r, const toml::value& at,
                                     const std::string& file) {
  TargetConfig t;
  const toml::value* id = r.find("id");
  if (id == nullptr) r.fail(at, "id", "is required");
  r.getInt("id", t.id, 0, 65535);
  r.getString("kind", t.kind, {"checkerboard", "apriltag", "tag_bundle"});
  r.getArray("sim_offset_m", t.simOffsetM, -100.0, 100.0);
  r.getArray("sim_hidden_s", t.simHiddenS, 0.0, 1e6);
  if (t.simHiddenS[1] < t.simHiddenS[0]) {
    r.fail(*r.find("sim_hidden_s"), "sim_hidden_s",
           fmt::format("must be [from, to] with from <= to, got [{}, {}]", t.simHiddenS[0],
                       t.simHiddenS[1]));
  }
  int lastTagId = 0;
  if (t.kind == "checkerboard") {
    readCheckerboard(r, at, t);
  } else if (t.kind == "apriltag") {
    lastTagId = readAprilTag(r, at, t);
  } else {
    readBundle(r, at, file, t);
  }
  // Keys of another kind are unknown here: a board's square_size_m on a tag is a mistake.
  r.finish();
  std::vector<TargetConfig> out{t};
  for (int tagId = t.tagId + 1; t.kind == "apriltag" && tagId <= lastTagId; ++tagId) {
    TargetConfig next = t;
    next.tagId = tagId;
    const int targetId = t.id + (tagId - t.tagId);
    if (targetId > 65535) r.fail(at, "tag_ids", "the range runs past target id 65535");
    next.id = static_cast<uint16_t>(targetId);
    out.push_back(next);
  }
  return out;
}

DaemonConfig readConfig(const toml::value& root, const std::string& file) {
  DaemonConfig c;
  c.path = file;
  TableReader top(root, "", file);

  if (const toml::value* d = top.find("daemon")) {
    TableReader r(*d, "daemon", file);
    r.getInt("camera_id", c.cameraId, 0, 65535);
    r.getDouble("status_period_s", c.statusPeriodS, 0.01, 3600.0);
    r.getDouble("max_reprojection_px", c.maxReprojectionPx, 0.0, 100.0, true);
    r.getString("log_level", c.logLevel, {"trace", "debug", "info", "warn", "error"});
    if (const toml::value* cpus = r.find("cpu_affinity")) {
      if (!cpus->is_array())
        r.fail(*cpus, "cpu_affinity", "must be a list of CPU numbers, e.g. [2, 3]");
      for (const toml::value& cpu : cpus->as_array()) {
        if (!cpu.is_integer() || cpu.as_integer() < 0 || cpu.as_integer() >= 1024) {
          r.fail(cpu, "cpu_affinity", "each entry must be a CPU number in 0..1023");
        }
        const int n = static_cast<int>(cpu.as_integer());
        for (const int other : c.cpuAffinity) {
          if (other == n) r.fail(cpu, "cpu_affinity", fmt::format("CPU {} listed twice", n));
        }
        c.cpuAffinity.push_back(n);
      }
    }
    r.getInt("sched_priority", c.schedPriority, 0, 99);
    r.getBool("lock_memory", c.lockMemory);
    r.finish();
  }
  if (const toml::value* cam = top.find("camera")) {
    TableReader r(*cam, "camera", file);
    r.getString("calibration", c.calibrationPath);
    r.finish();
    if (!c.calibrationPath.empty() && std::filesystem::path(c.calibrationPath).is_relative()) {
      // Relative to the config file, so a config and its calibration travel together.
      c.calibrationPath = (std::filesystem::path(file).parent_path() / c.calibrationPath)
                              .lexically_normal()
                              .string();
    }
  }
  const toml::value* src = top.find("source");
  if (src == nullptr)
    top.fail(root, "source", "is required (a [source] table with kind = \"sim\")");
  {
    TableReader r(*src, "source", file);
    std::string kind = "sim";
    const toml::value* k = r.find("kind");
    if (k == nullptr) r.fail(*src, "kind", "is required");
    r.getString("kind", kind, {"sim", "v4l2", "libcamera"});
    c.source = kind == "v4l2"        ? SourceKind::kV4l2
               : kind == "libcamera" ? SourceKind::kLibcamera
                                     : SourceKind::kSim;
    // Only the table of the chosen kind is read; another one is refused rather than ignored.
    for (const char* other : {"sim", "v4l2", "libcamera"}) {
      if (const toml::value* t = r.find(other); t != nullptr && kind != other) {
        r.fail(*t, other,
               fmt::format("is only read when kind = \"{}\" (kind is \"{}\")", other, kind));
      }
    }
    if (const toml::value* sim = r.find("sim")) {
      TableReader s(*sim, "source.sim", file);
      readSim(s, file, c.cameraId, c.sim);
    }
    if (c.source == SourceKind::kV4l2) {
      const toml::value* v = r.find("v4l2");
      if (v == nullptr) r.fail(*src, "v4l2", "is required with kind = \"v4l2\" (device = ...)");
      TableReader s(*v, "source.v4l2", file);
      readV4l2(s, *v, c.v4l2);
    }
    if (const toml::value* lc = r.find("libcamera")) {
      TableReader s(*lc, "source.libcamera", file);
      readLibcamera(s, c.libcamera);
    }
    r.finish();
  }
  const toml::value* targets = top.find("target");
  if (targets == nullptr || !targets->is_array() || targets->as_array().empty()) {
    top.fail(targets ? *targets : root, "target", "at least one [[target]] table is required");
  }
  const auto& arr = targets->as_array();
  for (std::size_t i = 0; i < arr.size(); ++i) {
    TableReader r(arr[i], fmt::format("target[{}]", i), file);
    for (TargetConfig& t : readTarget(r, arr[i], file)) {
      for (const TargetConfig& other : c.targets) {
        if (other.id == t.id) r.fail(arr[i], "id", fmt::format("duplicate target id {}", t.id));
        if (t.kind == "apriltag" && other.kind == "apriltag" && other.family == t.family &&
            other.tagId == t.tagId) {
          r.fail(arr[i], "tag_id",
                 fmt::format("{} id {} is already target {}", tagFamilyName(t.family), t.tagId,
                             other.id));
        }
      }
      c.targets.push_back(std::move(t));
      if (c.targets.size() > kMaxConfigTargets) {
        top.fail(
            *targets, "target",
            fmt::format("at most {} targets (tag ranges count one per id)", kMaxConfigTargets));
      }
    }
  }
  if (const toml::value* a = top.find("apriltag")) {
    TableReader r(*a, "apriltag", file);
    readAprilTagTable(r, c.apriltag);
  }
  if (const toml::value* l = top.find("lcm")) {
    TableReader r(*l, "lcm", file);
    r.getString("url", c.lcm.url);
    if (const std::string why = lcmUrlProblem(c.lcm.url, LcmUrlUse::kPublish); !why.empty())
      r.fail(*r.find("url"), "url", why);
    r.getString("pose_channel", c.lcm.poseChannel);
    r.getString("status_channel", c.lcm.statusChannel);
    r.getString("truth_channel", c.lcm.truthChannel);
    r.getString("world_truth_channel", c.lcm.worldTruthChannel);
    for (const char* key :
         {"pose_channel", "status_channel", "truth_channel", "world_truth_channel"}) {
      if (const toml::value* v = r.find(key); v && v->as_string().str.empty())
        r.fail(*v, key, "must not be empty");
    }
    // LCM refuses to publish on a longer name, and two message types on one channel would be
    // decoded as each other by every subscriber.
    const std::array<std::pair<const char*, const std::string*>, 4> channels{
        {{"pose_channel", &c.lcm.poseChannel},
         {"status_channel", &c.lcm.statusChannel},
         {"truth_channel", &c.lcm.truthChannel},
         {"world_truth_channel", &c.lcm.worldTruthChannel}}};
    for (std::size_t i = 0; i < channels.size(); ++i) {
      const auto& [key, name] = channels[i];
      const toml::value* v = r.find(key);
      if (name->size() > kMaxLcmChannelBytes) {
        r.fail(v ? *v : *l, key,
               fmt::format("must be at most {} bytes (LCM's limit), got {}", kMaxLcmChannelBytes,
                           name->size()));
      }
      for (std::size_t j = 0; j < i; ++j) {
        if (*channels[j].second == *name) {
          r.fail(v ? *v : *l, key,
                 fmt::format("must differ from {} (both are \"{}\")", channels[j].first, *name));
        }
      }
    }
    r.finish();
  }
  if (const toml::value* t = top.find("snapshot")) {
    TableReader r(*t, "snapshot", file);
    r.getBool("enabled", c.snapshot.enabled);
    r.getDouble("period_s", c.snapshot.periodS, 0.05, 3600.0);
    r.getString("channel", c.snapshot.channel);
    r.getInt("max_width", c.snapshot.maxWidth, 16, 8192);
    r.getInt("jpeg_quality", c.snapshot.jpegQuality, 1, 100);
    if (const toml::value* v = r.find("channel")) {
      if (c.snapshot.channel.empty()) r.fail(*v, "channel", "must not be empty");
      if (c.snapshot.channel.size() > kMaxLcmChannelBytes) {
        r.fail(*v, "channel",
               fmt::format("must be at most {} bytes (LCM's limit), got {}", kMaxLcmChannelBytes,
                           c.snapshot.channel.size()));
      }
    }
    for (const std::string* other : {&c.lcm.poseChannel, &c.lcm.statusChannel, &c.lcm.truthChannel,
                                     &c.lcm.worldTruthChannel}) {
      if (*other == c.snapshot.channel) {
        const toml::value* v = r.find("channel");
        r.fail(v ? *v : *t, "channel",
               fmt::format("must differ from the [lcm] channels (\"{}\" is one)", *other));
      }
    }
    r.finish();
  }
  top.finish();
  return c;
}

}  // namespace

AprilTagOptions daemonAprilTagDefaults() {
  AprilTagOptions o;
  o.minWhiteBlackDiff = 15;
  o.maxCpuShare = 0.25;
  return o;
}

std::optional<DaemonConfig> parseConfig(const std::string& text, const std::string& name,
                                        std::string* error) {
  return parseTomlText(text, name, error,
                       [&](const toml::value& root) { return readConfig(root, name); });
}

std::optional<DaemonConfig> loadConfig(const std::string& path, std::string* error) {
  std::string text;
  if (!readTextFile(path, &text, error)) return std::nullopt;
  return parseConfig(text, path, error);
}

std::string formatConfig(const DaemonConfig& c) {
  std::string out;
  out += fmt::format("# effective configuration of {}\n", c.path);
  out += fmt::format(
      "[daemon]\ncamera_id = {}\nstatus_period_s = {}\nmax_reprojection_px = {}\n"
      "log_level = \"{}\"\ncpu_affinity = [{}]\nsched_priority = {}\nlock_memory = {}\n\n",
      c.cameraId, c.statusPeriodS, c.maxReprojectionPx, c.logLevel, fmt::join(c.cpuAffinity, ", "),
      c.schedPriority, c.lockMemory);
  if (!c.calibrationPath.empty()) {
    out += fmt::format("[camera]\ncalibration = \"{}\"\n\n", c.calibrationPath);
  } else {
    out += "[camera]\n# calibration: none, the synthetic camera's exact intrinsics are used\n\n";
  }
  if (c.source == SourceKind::kV4l2) {
    const V4l2Settings& v = c.v4l2;
    out += fmt::format(
        "[source]\nkind = \"v4l2\"\n\n[source.v4l2]\ndevice = {}\nwidth = {}\nheight = {}\n"
        "fps = {}\npixel_format = \"{}\"\nbuffers = {}\ninput = {}\n",
        quoted(v.device), v.width, v.height, v.fps, v.pixelFormat, v.buffers, v.input);
    out += v.exposureUs >= 0 ? fmt::format("exposure_us = {}\n", v.exposureUs)
                             : "# exposure_us: not set, the camera's automatic exposure\n";
    out += v.gain >= 0 ? fmt::format("gain = {}\n", v.gain)
                       : "# gain: not set, the camera's own gain\n";
    out += fmt::format("stall_timeout_ms = {}\n", v.stallTimeoutMs);
    if (!v.controls.empty()) {
      out += "\n[source.v4l2.controls]\n";
      for (const auto& ctl : v.controls)
        out += fmt::format("{} = {}\n", quoted(ctl.name), ctl.value);
    }
    out += "\n";
  } else if (c.source == SourceKind::kLibcamera) {
    const LibcameraSettings& l = c.libcamera;
    out += fmt::format(
        "[source]\nkind = \"libcamera\"\n\n[source.libcamera]\ncamera_id = {}\nwidth = {}\n"
        "height = {}\npixel_format = \"{}\"\nbuffers = {}\n\n",
        quoted(l.cameraId), l.width, l.height, l.pixelFormat, l.buffers);
  }
  const SimSourceConfig& s = c.sim;
  if (c.source == SourceKind::kSim) out += "[source]\nkind = \"sim\"\n\n[source.sim]\n";
  if (c.source == SourceKind::kSim)
    out += fmt::format(
        "width = {}\nheight = {}\nvertical_fov_deg = {}\nfps = {}\nrealtime = {}\nmotion = \"{}\"\n"
        "distance_m = {}\ndepth_amplitude_m = {}\nlateral_amplitude_m = {}\nmax_tilt_deg = "
        "{}\nmax_roll_deg = {}\n"
        "period_s = {}\nroll_deg = {}\npitch_deg = {}\nyaw_deg = {}\noffset_x_m = {}\n"
        "offset_y_m = {}\nframes = {}\nbackground = \"{}\"\n\n",
        s.width, s.height, s.verticalFovDeg, s.fps, s.realtime, s.motion, s.distanceM,
        s.depthAmplitudeM, s.lateralAmplitudeM, s.maxTiltDeg, s.maxRollDeg, s.periodS, s.rollDeg,
        s.pitchDeg, s.yawDeg, s.offsetXM, s.offsetYM, s.frames, s.background);
  if (c.source == SourceKind::kSim &&
      (!s.extrinsicsPath.empty() || s.timeBase != "start" || s.clockOffsetMs != 0)) {
    // Written only when used, so the default configuration prints as before.
    out.resize(out.size() - 1);
    out += fmt::format("time_base = \"{}\"\nclock_offset_ms = {}\n", s.timeBase, s.clockOffsetMs);
    if (!s.extrinsicsPath.empty())
      out += fmt::format("extrinsics = {}\n", quoted(s.extrinsicsPath));
    out += "\n";
  }
  for (const TargetConfig& t : c.targets) {
    out += fmt::format("[[target]]\nid = {}\nkind = \"{}\"\n", t.id, t.kind);
    if (t.kind == "checkerboard") {
      out += fmt::format(
          "inner_corners = [{}, {}]\nsquare_size_m = {}\nmargin_m = {}\ndetector = \"{}\"\n"
          "fast_check = {}\ncentred_profiles_below_px = {}\n",
          t.innerCornersX, t.innerCornersY, t.squareSizeM, t.marginM, boardDetectorName(t.detector),
          t.fastCheck, t.centredProfilesBelowPx);
    } else if (t.kind == "apriltag") {
      out += fmt::format("family = \"{}\"\ntag_id = {}\nsize_m = {}\npaper_m = {}\n",
                         tagFamilyName(t.family), t.tagId, t.tagSizeM, t.paperM);
    } else {
      out += fmt::format("layout = {}  # {}: {} {} tags\n", quoted(t.layoutPath), t.layout.name,
                         t.layout.tags.size(), tagFamilyName(t.layout.family));
    }
    if (t.simOffsetM != std::array<double, 3>{}) {
      out += fmt::format("sim_offset_m = [{}, {}, {}]\n", t.simOffsetM[0], t.simOffsetM[1],
                         t.simOffsetM[2]);
    }
    if (t.simHiddenS[1] > t.simHiddenS[0]) {
      out += fmt::format("sim_hidden_s = [{}, {}]\n", t.simHiddenS[0], t.simHiddenS[1]);
    }
    out += "\n";
  }
  out += aprilTagTableText(c.apriltag);
  out += fmt::format(
      "[lcm]\nurl = \"{}\"\npose_channel = \"{}\"\nstatus_channel = \"{}\"\ntruth_channel = "
      "\"{}\"\n",
      c.lcm.url, c.lcm.poseChannel, c.lcm.statusChannel, c.lcm.truthChannel);
  if (c.lcm.worldTruthChannel != LcmConfig{}.worldTruthChannel) {
    out += fmt::format("world_truth_channel = \"{}\"\n", c.lcm.worldTruthChannel);
  }
  const SnapshotConfig& snap = c.snapshot;
  out += fmt::format(
      "\n[snapshot]\nenabled = {}\nperiod_s = {}\nchannel = \"{}\"\nmax_width = {}\n"
      "jpeg_quality = {}\n",
      snap.enabled, snap.periodS, snap.channel, snap.maxWidth, snap.jpegQuality);
  return out;
}

}  // namespace edgetrack
