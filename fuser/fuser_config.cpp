// SPDX-License-Identifier: Apache-2.0
// edgetrack-fuser's configuration file: its schema, its defaults and its validation.
#include "fuser/fuser_config.h"

#include <cmath>
#include <filesystem>
#include <utility>

#include <fmt/format.h>
#include <toml.hpp>

#include "common/toml_reader.h"
#include "transport/lcm_url.h"

namespace edgetrack {
namespace {

// LCM_MAX_CHANNEL_NAME_LENGTH in lcm.h.
constexpr std::size_t kMaxLcmChannelBytes = 63;

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

// A channel key: non-empty and within LCM's limit.
void getChannel(TomlTableReader& r, const toml::value& table, const char* key, std::string& out) {
  r.getString(key, out);
  const toml::value* v = r.find(key);
  if (out.empty()) r.fail(v ? *v : table, key, "must not be empty");
  if (out.size() > kMaxLcmChannelBytes) {
    r.fail(v ? *v : table, key,
           fmt::format("must be at most {} bytes (LCM's limit), got {}", kMaxLcmChannelBytes,
                       out.size()));
  }
}

// Seconds in the file, microseconds in the options.
void getMicroseconds(TomlTableReader& r, const char* key, int64_t& out, double loS, double hiS) {
  double s = static_cast<double>(out) * 1e-6;
  r.getDouble(key, s, loS, hiS, true);
  out = static_cast<int64_t>(std::llround(s * 1e6));
}

void readFilter(TomlTableReader& r, const toml::value& table, FuserConfig& c) {
  PoseFilterOptions& f = c.filter;
  r.getDouble("acceleration_noise", f.accelerationNoise, 0.0, 1e6, true);
  r.getDouble("angular_acceleration_noise", f.angularAccelerationNoise, 0.0, 1e6, true);
  r.getDouble("initial_velocity_sigma_mps", f.initialVelocitySigmaMps, 0.0, 1e3, true);
  r.getDouble("initial_angular_velocity_sigma_radps", f.initialAngularVelocitySigmaRadps, 0.0, 1e3,
              true);
  r.getDouble("gate_chi2", f.gateChi2, 0.0, 1e9, true);
  r.getInt("acquire_measurements", f.acquireMeasurements, 1, 1000);
  getMicroseconds(r, "coast_after_s", f.coastAfterUs, 0.0, 3600.0);
  getMicroseconds(r, "lost_after_s", f.lostAfterUs, 0.0, 3600.0);
  if (f.lostAfterUs <= f.coastAfterUs) {
    const toml::value* v = r.find("lost_after_s");
    r.fail(v ? *v : table, "lost_after_s", "must be longer than coast_after_s");
  }
  r.getDouble("default_position_sigma_m", c.defaultPositionSigmaM, 0.0, 10.0, true);
  r.getDouble("default_rotation_sigma_rad", c.defaultRotationSigmaRad, 0.0, 3.2, true);
  r.getDouble("floor_position_sigma_m", c.floorPositionSigmaM, 0.0, 10.0, true);
  r.getDouble("floor_rotation_sigma_rad", c.floorRotationSigmaRad, 0.0, 3.2, true);
  r.finish();
}

void readClock(TomlTableReader& r, const toml::value& table, ClockSyncOptions& o) {
  r.getInt("window_samples", o.windowSamples, 2, ClockSync::kMaxWindowSamples);
  double ms = static_cast<double>(o.mergeSpacingUs) / 1e3;
  r.getDouble("merge_spacing_ms", ms, 0.0, 60'000.0);
  o.mergeSpacingUs = std::llround(ms * 1e3);
  getMicroseconds(r, "max_age_s", o.maxAgeUs, 0.0, 86'400.0);
  r.getInt("buckets", o.buckets, 2, ClockSync::kMaxBuckets);
  r.getInt("min_samples", o.minSamples, 2, ClockSync::kMaxWindowSamples);
  getMicroseconds(r, "min_drift_span_s", o.minDriftSpanUs, 0.0, 86'400.0);
  r.getDouble("max_drift_ppm", o.maxDriftPpm, 0.0, 1e5);
  ms = static_cast<double>(o.stepThresholdUs) / 1e3;
  r.getDouble("step_threshold_ms", ms, 0.0, 3.6e6, true);
  o.stepThresholdUs = std::llround(ms * 1e3);
  r.getInt("step_confirm_samples", o.stepConfirmSamples, 1, ClockSync::kMaxPendingSamples);
  ms = static_cast<double>(o.realtimeStepThresholdUs) / 1e3;
  r.getDouble("realtime_step_threshold_ms", ms, 0.0, 3.6e6, true);
  o.realtimeStepThresholdUs = std::llround(ms * 1e3);
  r.getInt("assumed_min_delay_us", o.assumedMinDelayUs, 0, 10'000'000);
  if (const std::string why = o.validate(); !why.empty()) r.fail(table, "", why);
  r.finish();
}

FuserCameraConfig readCamera(TomlTableReader& r, const toml::value& table,
                             const std::string& file) {
  FuserCameraConfig cam;
  if (r.find("camera_id") == nullptr) r.fail(table, "camera_id", "is required");
  r.getInt("camera_id", cam.cameraId, 0, 65535);
  getChannel(r, table, "pose_channel", cam.poseChannel);
  getChannel(r, table, "status_channel", cam.statusChannel);
  if (cam.poseChannel == cam.statusChannel) {
    r.fail(r.find("status_channel") ? *r.find("status_channel") : table, "status_channel",
           fmt::format("must differ from pose_channel (both are \"{}\")", cam.poseChannel));
  }
  if (r.find("extrinsics") == nullptr) {
    r.fail(table, "extrinsics", "is required: the camera's extrinsics YAML (world from camera)");
  }
  r.getString("extrinsics", cam.extrinsicsPath);
  if (std::filesystem::path(cam.extrinsicsPath).is_relative()) {
    cam.extrinsicsPath = (std::filesystem::path(file).parent_path() / cam.extrinsicsPath)
                             .lexically_normal()
                             .string();
  }
  std::string error;
  auto extrinsics = loadExtrinsicsFile(cam.extrinsicsPath, &error);
  if (!extrinsics) r.fail(*r.find("extrinsics"), "extrinsics", error);
  if (extrinsics->cameraId != cam.cameraId) {
    r.fail(*r.find("extrinsics"), "extrinsics",
           fmt::format("{} is camera {}'s, not camera {}'s", cam.extrinsicsPath,
                       extrinsics->cameraId, cam.cameraId));
  }
  cam.extrinsics = std::move(*extrinsics);
  r.finish();
  return cam;
}

FuserConfig readConfig(const toml::value& root, const std::string& file) {
  FuserConfig c;
  c.path = file;
  TomlTableReader top(root, "", file);
  if (const toml::value* t = top.find("fuser")) {
    TomlTableReader r(*t, "fuser", file);
    r.getString("log_level", c.logLevel, {"trace", "debug", "info", "warn", "error"});
    r.getDouble("camera_timeout_s", c.cameraTimeoutS, 0.0, 3600.0, true);
    r.finish();
  }
  if (const toml::value* t = top.find("lcm")) {
    TomlTableReader r(*t, "lcm", file);
    r.getString("url", c.lcmUrl);
    for (const LcmUrlUse use : {LcmUrlUse::kPublish, LcmUrlUse::kSubscribe}) {
      if (const std::string why = lcmUrlProblem(c.lcmUrl, use); !why.empty())
        r.fail(*r.find("url"), "url", why);
    }
    r.finish();
  }
  if (const toml::value* t = top.find("output")) {
    TomlTableReader r(*t, "output", file);
    getChannel(r, *t, "fused_channel", c.fusedChannel);
    getChannel(r, *t, "status_channel", c.statusChannel);
    r.getDouble("status_period_s", c.statusPeriodS, 0.01, 3600.0);
    r.getString("predicted_channel", c.predictedChannel);
    if (!c.predictedChannel.empty()) getChannel(r, *t, "predicted_channel", c.predictedChannel);
    r.getDouble("predicted_rate_hz", c.predictedRateHz, 0.0, 10'000.0, true);
    r.finish();
  }
  if (const toml::value* t = top.find("filter")) {
    TomlTableReader r(*t, "filter", file);
    readFilter(r, *t, c);
  }
  if (const toml::value* t = top.find("clock")) {
    TomlTableReader r(*t, "clock", file);
    readClock(r, *t, c.clock);
  }
  const toml::value* cams = top.find("camera");
  if (cams == nullptr || !cams->is_array() || cams->as_array().empty()) {
    top.fail(cams ? *cams : root, "camera", "at least one [[camera]] table is required");
  }
  const auto& arr = cams->as_array();
  if (arr.size() > static_cast<std::size_t>(FuserConfig::kMaxCameras)) {
    top.fail(*cams, "camera", fmt::format("at most {} cameras", FuserConfig::kMaxCameras));
  }
  for (std::size_t i = 0; i < arr.size(); ++i) {
    TomlTableReader r(arr[i], fmt::format("camera[{}]", i), file);
    FuserCameraConfig cam = readCamera(r, arr[i], file);
    for (const FuserCameraConfig& other : c.cameras) {
      if (other.cameraId == cam.cameraId)
        r.fail(arr[i], "camera_id", fmt::format("duplicate camera id {}", cam.cameraId));
    }
    c.cameras.push_back(std::move(cam));
  }
  top.finish();

  // One channel, one type: a pose channel that is also some camera's status channel, or one of
  // the outputs, would have every subscriber decode one type as another.
  const auto clash = [&](const std::string& name, const char* what) {
    top.fail(root, what, fmt::format("channel \"{}\" is used for two kinds of message", name));
  };
  std::vector<std::pair<std::string, const char*>> outputs = {{c.fusedChannel, "output"},
                                                              {c.statusChannel, "output"}};
  if (!c.predictedChannel.empty()) outputs.emplace_back(c.predictedChannel, "output");
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (outputs[i].first == outputs[j].first) clash(outputs[i].first, "output");
    }
  }
  for (const FuserCameraConfig& a : c.cameras) {
    for (const FuserCameraConfig& b : c.cameras) {
      if (a.poseChannel == b.statusChannel) clash(a.poseChannel, "camera");
    }
    for (const auto& [name, what] : outputs) {
      if (a.poseChannel == name || a.statusChannel == name) clash(name, what);
    }
  }
  return c;
}

}  // namespace

std::optional<FuserConfig> parseFuserConfig(const std::string& text, const std::string& name,
                                            std::string* error) {
  return parseTomlText(text, name, error,
                       [&](const toml::value& root) { return readConfig(root, name); });
}

std::optional<FuserConfig> loadFuserConfig(const std::string& path, std::string* error) {
  std::string text;
  if (!readTextFile(path, &text, error)) return std::nullopt;
  return parseFuserConfig(text, path, error);
}

std::string formatFuserConfig(const FuserConfig& c) {
  std::string out = fmt::format("# effective configuration of {}\n", c.path);
  out += fmt::format("[fuser]\nlog_level = \"{}\"\ncamera_timeout_s = {}\n\n", c.logLevel,
                     c.cameraTimeoutS);
  out += fmt::format("[lcm]\nurl = {}\n\n", quoted(c.lcmUrl));
  out += fmt::format(
      "[output]\nfused_channel = {}\nstatus_channel = {}\nstatus_period_s = {}\n"
      "predicted_channel = {}{}\npredicted_rate_hz = {}\n\n",
      quoted(c.fusedChannel), quoted(c.statusChannel), c.statusPeriodS, quoted(c.predictedChannel),
      c.predictedChannel.empty() ? "  # no predicted output" : "", c.predictedRateHz);
  const PoseFilterOptions& f = c.filter;
  out += fmt::format(
      "[filter]\nacceleration_noise = {}\nangular_acceleration_noise = {}\n"
      "initial_velocity_sigma_mps = {}\ninitial_angular_velocity_sigma_radps = {}\n"
      "gate_chi2 = {}\nacquire_measurements = {}\ncoast_after_s = {}\nlost_after_s = {}\n"
      "default_position_sigma_m = {}\ndefault_rotation_sigma_rad = {}\n"
      "floor_position_sigma_m = {}\nfloor_rotation_sigma_rad = {}\n\n",
      f.accelerationNoise, f.angularAccelerationNoise, f.initialVelocitySigmaMps,
      f.initialAngularVelocitySigmaRadps, f.gateChi2, f.acquireMeasurements, f.coastAfterUs / 1e6,
      f.lostAfterUs / 1e6, c.defaultPositionSigmaM, c.defaultRotationSigmaRad,
      c.floorPositionSigmaM, c.floorRotationSigmaRad);
  const ClockSyncOptions& k = c.clock;
  out += fmt::format(
      "[clock]\nwindow_samples = {}\nmerge_spacing_ms = {}\nmax_age_s = {}\nbuckets = {}\n"
      "min_samples = {}\nmin_drift_span_s = {}\nmax_drift_ppm = {}\nstep_threshold_ms = {}\n"
      "step_confirm_samples = {}\nrealtime_step_threshold_ms = {}\nassumed_min_delay_us = {}\n\n",
      k.windowSamples, k.mergeSpacingUs / 1e3, k.maxAgeUs / 1e6, k.buckets, k.minSamples,
      k.minDriftSpanUs / 1e6, k.maxDriftPpm, k.stepThresholdUs / 1e3, k.stepConfirmSamples,
      k.realtimeStepThresholdUs / 1e3, k.assumedMinDelayUs);
  for (const FuserCameraConfig& cam : c.cameras) {
    const Pose& p = cam.extrinsics.worldFromCamera;
    out += fmt::format(
        "[[camera]]\ncamera_id = {}\npose_channel = {}\nstatus_channel = {}\nextrinsics = {}\n"
        "# world from camera: position_m [{}, {}, {}], orientation_wxyz [{}, {}, {}, {}] ({})\n\n",
        cam.cameraId, quoted(cam.poseChannel), quoted(cam.statusChannel),
        quoted(cam.extrinsicsPath), p.positionM.x(), p.positionM.y(), p.positionM.z(),
        p.orientation.w(), p.orientation.x(), p.orientation.y(), p.orientation.z(),
        cam.extrinsics.method.empty() ? "no method given" : cam.extrinsics.method);
  }
  return out;
}

}  // namespace edgetrack
