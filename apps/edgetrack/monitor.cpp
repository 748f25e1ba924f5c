// SPDX-License-Identifier: Apache-2.0
// edgetrack monitor: subscribes to the daemon's channels and prints poses, rate, latency and error.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/common/exit_codes.h"
#include "apps/edgetrack/commands.h"
#include "common/clock.h"
#include "common/pose.h"
#include "edgetrack/lcmt_fused_target.hpp"
#include "edgetrack/lcmt_fusion_status.hpp"
#include "edgetrack/lcmt_pose.hpp"
#include "edgetrack/lcmt_status.hpp"
#include "edgetrack/lcmt_truth.hpp"
#include "transport/decode.h"
#include "transport/lcm_bus.h"
#include "transport/lcm_url.h"
#include "transport/status_names.h"

namespace edgetrack {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// The daemon's default [lcm] url, used when neither --url nor $LCM_DEFAULT_URL says otherwise.
constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";
// A daemon publishes status every second and poses at the frame rate: this long without a word
// means the monitor is listening in the wrong place (or nothing runs), which is worth saying.
constexpr int64_t kSilenceWarningUs = 3'000'000;

struct MonitorOptions {
  std::string url;  // empty: $LCM_DEFAULT_URL, else kDefaultUrl
  std::string poseChannel = "EDGETRACK_POSE";
  std::string statusChannel = "EDGETRACK_STATUS";
  std::string truthChannel = "EDGETRACK_TRUTH";
  // edgetrack-fuser's outputs ([output] of config/fuser.toml).
  std::string fusedChannel = "EDGETRACK_FUSED";
  std::string fusionStatusChannel = "EDGETRACK_FUSION_STATUS";
  // lcmt_truth in the world frame (a synthetic camera with [source.sim] extrinsics): fused
  // targets are compared with it. Empty: no fused error.
  std::string worldTruthChannel;
  long count = 0;       // stop after this many poses; 0 = run until interrupted
  double timeoutS = 0;  // give up after this long; 0 = never
  bool json = false;
  bool quiet = false;           // summary only
  double checkPositionMm = -1;  // fail if any matched pose's position error exceeds this
  double checkAngleDeg = -1;    // fail if any matched pose's angle error exceeds this
  long minPoses = 0;            // fail if fewer poses arrived
};

std::atomic<bool> gStop{false};
void onSignal(int) { gStop = true; }

Pose poseOf(const double p[3], const double q[4]) {
  Pose out;
  out.positionM = Eigen::Vector3d(p[0], p[1], p[2]);
  out.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
  return out;
}

// "ENODEV" for 19; "none" for 0 (the status field's "no error yet").
const char* errnoName(int32_t err) {
  if (err == 0) return "none";
  const char* name = strerrorname_np(err);
  return name != nullptr ? name : "unknown";
}

void printJson(const nlohmann::json& line) {
  std::fputs(line.dump().c_str(), stdout);
  std::fputc('\n', stdout);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t rank = static_cast<std::size_t>(std::ceil(p / 100.0 * v.size()));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}

class Monitor {
 public:
  explicit Monitor(const MonitorOptions& options) : o_(options) {}

  int run() {
    // LCM itself reads $LCM_DEFAULT_URL only for an empty URL; the monitor does the same, so one
    // exported variable points every LCM tool of a shell at the same network.
    std::string urlSource = "--url";
    if (o_.url.empty()) {
      const char* env = std::getenv("LCM_DEFAULT_URL");
      urlSource = env != nullptr && *env != '\0' ? "LCM_DEFAULT_URL" : "the default";
      o_.url = env != nullptr && *env != '\0' ? env : kDefaultUrl;
    }
    if (const std::string why = lcmUrlProblem(o_.url, LcmUrlUse::kSubscribe); !why.empty()) {
      std::fprintf(stderr, "edgetrack monitor: %s: %s\n", urlSource.c_str(), why.c_str());
      return kExitUsage;
    }
    std::string error;
    auto bus = LcmBus::create(o_.url, &error);
    if (!bus) {
      std::fprintf(stderr, "edgetrack monitor: LCM: %s\n", error.c_str());
      return kExitRuntime;
    }
    const auto sub = [&](const std::string& ch, auto member) {
      return bus->subscribeRaw(ch, [this, member](const char*, const uint8_t* d, std::size_t n,
                                                  int64_t) { (this->*member)(d, n); });
    };
    if (sub(o_.poseChannel, &Monitor::onPose) < 0 ||
        sub(o_.statusChannel, &Monitor::onStatus) < 0 ||
        sub(o_.truthChannel, &Monitor::onTruth) < 0 ||
        sub(o_.fusedChannel, &Monitor::onFused) < 0 ||
        sub(o_.fusionStatusChannel, &Monitor::onFusionStatus) < 0 ||
        (!o_.worldTruthChannel.empty() && sub(o_.worldTruthChannel, &Monitor::onWorldTruth) < 0)) {
      std::fprintf(stderr, "edgetrack monitor: cannot subscribe\n");
      return kExitRuntime;
    }
    if (!o_.json && !o_.quiet) {
      std::printf("listening on %s (%s): %s %s %s %s %s\n", o_.url.c_str(), urlSource.c_str(),
                  o_.poseChannel.c_str(), o_.statusChannel.c_str(), o_.truthChannel.c_str(),
                  o_.fusedChannel.c_str(), o_.fusionStatusChannel.c_str());
      std::fflush(stdout);
    }
    signal(SIGINT, onSignal);
    signal(SIGTERM, onSignal);
    const int64_t start = monotonicUtime();
    lastPoseUtime_ = lastStatusUtime_ = start;
    while (!gStop && (o_.count <= 0 || poses_ < o_.count)) {
      const int64_t now = monotonicUtime();
      if (o_.timeoutS > 0 && now - start > o_.timeoutS * 1e6) break;
      warnIfSilent(now);
      const int rc = bus->handleTimeout(100);
      if (rc < 0 && rc != -EINTR) {
        std::fprintf(stderr, "edgetrack monitor: LCM receive failed\n");
        return kExitRuntime;
      }
    }
    return summarise();
  }

 private:
  // Once per silence, on stderr (stdout may be a pipe of JSON): nothing at all points at the URL
  // or the network namespace; status without poses at the targets.
  void warnIfSilent(int64_t now) {
    if (now - lastPoseUtime_ < kSilenceWarningUs) {
      warnedSilence_ = false;
      return;
    }
    if (warnedSilence_) return;
    warnedSilence_ = true;
    const double seconds = (now - lastPoseUtime_) / 1e6;
    if (now - lastStatusUtime_ >= kSilenceWarningUs) {
      std::fprintf(stderr,
                   "edgetrack monitor: no message on %s for %.0f s: is edgetrackd running, and on "
                   "this LCM URL (%s) and in this network namespace?\n",
                   o_.poseChannel.c_str(), seconds, o_.url.c_str());
    } else {
      std::fprintf(stderr,
                   "edgetrack monitor: no message on %s for %.0f s, but %s arrives: edgetrackd "
                   "runs and finds no target\n",
                   o_.poseChannel.c_str(), seconds, o_.statusChannel.c_str());
    }
  }

  struct TruthEntry {
    int64_t sequence = -1;
    int32_t targetId = -1;
    Pose pose;
  };

  void onTruth(const uint8_t* data, std::size_t size) {
    lcmt_truth t{};
    if (decode(data, size, &t) < 0) {
      ++malformed_;
      return;
    }
    TruthEntry& e = truths_[truthNext_++ % truths_.size()];
    e.sequence = t.sequence;
    e.targetId = t.target_id;
    e.pose = poseOf(t.position_m, t.orientation_wxyz);
  }

  // World truth, stamped on its camera's host clock; matched to a fused state on the master's
  // clock through the fuser's estimate of that camera's offset (its latest status).
  struct WorldTruthEntry {
    int64_t exposureUtime = 0;
    int32_t cameraId = -1;
    int32_t targetId = -1;
    Pose pose;
  };

  void onWorldTruth(const uint8_t* data, std::size_t size) {
    lcmt_truth t{};
    if (decode(data, size, &t) < 0) {
      ++malformed_;
      return;
    }
    WorldTruthEntry& e = worldTruths_[worldTruthNext_++ % worldTruths_.size()];
    e.exposureUtime = t.exposure_utime;
    e.cameraId = t.camera_id;
    e.targetId = t.target_id;
    e.pose = poseOf(t.position_m, t.orientation_wxyz);
  }

  // The world truth of targetId at masterUtime (within 2 ms), or nullptr.
  const WorldTruthEntry* findWorldTruth(int64_t masterUtime, int32_t targetId) const {
    const WorldTruthEntry* best = nullptr;
    double bestGap = 2000;
    for (const WorldTruthEntry& e : worldTruths_) {
      if (e.targetId != targetId) continue;
      const auto offset = clockOffsetsUs_.find(e.cameraId);
      if (offset == clockOffsetsUs_.end()) continue;
      const double gap =
          std::abs(static_cast<double>(e.exposureUtime) + offset->second - masterUtime);
      if (gap < bestGap) {
        bestGap = gap;
        best = &e;
      }
    }
    return best;
  }

  const TruthEntry* findTruth(int64_t sequence, int32_t targetId) const {
    for (const TruthEntry& e : truths_) {
      if (e.sequence == sequence && e.targetId == targetId) return &e;
    }
    return nullptr;
  }

  void onStatus(const uint8_t* data, std::size_t size) {
    lcmt_status s{};
    if (decode(data, size, &s) < 0) {
      ++malformed_;
      return;
    }
    lastStatusUtime_ = monotonicUtime();
    if (o_.quiet) return;
    if (o_.json) {
      printJson({{"type", "status"},
                 {"state", stateName(s.state)},
                 {"frames_received", s.frames_received},
                 {"frames_dropped", s.frames_dropped},
                 {"poses_published", s.poses_published},
                 {"frame_rate_hz", s.frame_rate_hz},
                 {"pose_rate_hz", s.pose_rate_hz},
                 {"latency_p50_us", s.latency_p50_us},
                 {"latency_p99_us", s.latency_p99_us},
                 {"latency_max_us", s.latency_max_us},
                 {"time_in_state_us", s.time_in_state_us},
                 {"camera_losses", s.camera_losses},
                 {"camera_reopens", s.camera_reopens},
                 {"camera_open_failures", s.camera_open_failures},
                 {"camera_last_error", errnoName(s.camera_last_errno)},
                 {"camera_retry_in_us", s.camera_retry_in_us},
                 {"detection_cpu_share", s.detection_cpu_share},
                 {"detections_run", s.detections_run},
                 {"detections_skipped", s.detections_skipped}});
    } else {
      std::string found;
      for (int i = 0; i < std::min<int>(s.num_targets, lcmt_status::MAX_TARGETS); ++i) {
        found += fmt::format(" {}:{:.0f}%", s.target_id[i], 100.0 * s.target_found_rate[i]);
      }
      std::printf(
          "status  %-9s frames %lld (dropped %lld) %.1f Hz, poses %.1f Hz, publish latency p50 "
          "%.2f ms p99 %.2f ms max %.2f ms, found%s\n",
          stateName(s.state), static_cast<long long>(s.frames_received),
          static_cast<long long>(s.frames_dropped), s.frame_rate_hz, s.pose_rate_hz,
          s.latency_p50_us / 1e3, s.latency_p99_us / 1e3, s.latency_max_us / 1e3, found.c_str());
      // Full tag detection's cost, where there is any: what the CPU budget bounds.
      if (s.detections_run > 0 || s.detections_skipped > 0) {
        std::printf("detect  %.1f %% of a core, %lld detections, %lld skipped for budget\n",
                    100.0 * s.detection_cpu_share, static_cast<long long>(s.detections_run),
                    static_cast<long long>(s.detections_skipped));
      }
      // A camera that has had trouble says so on a line of its own, with what the operator needs:
      // how often, the cause, and when the next try is.
      if (s.camera_losses > 0 || s.camera_open_failures > 0 ||
          s.state == lcmt_status::STATE_CAMERA_LOST ||
          s.state == lcmt_status::STATE_WAITING_FOR_CAMERA) {
        std::printf(
            "camera  %s for %.1f s, lost %lld times, reopened %lld, failed opens %d, last error "
            "%s, next try in %.1f s\n",
            stateName(s.state), s.time_in_state_us / 1e6, static_cast<long long>(s.camera_losses),
            static_cast<long long>(s.camera_reopens), s.camera_open_failures,
            errnoName(s.camera_last_errno), s.camera_retry_in_us / 1e6);
      }
    }
    std::fflush(stdout);
  }

  static const char* fusedStateName(int8_t state) {
    switch (state) {
      case lcmt_fused_target::STATE_ACQUIRED:
        return "ACQUIRED";
      case lcmt_fused_target::STATE_TRACKING:
        return "TRACKING";
      case lcmt_fused_target::STATE_COASTING:
        return "COASTING";
      case lcmt_fused_target::STATE_LOST:
        return "LOST";
      default:
        return "INVALID";
    }
  }

  // edgetrack-fuser's world-frame state of a target (every update, and its state changes).
  void onFused(const uint8_t* data, std::size_t size) {
    lcmt_fused_target f{};
    if (decode(data, size, &f) < 0) {
      ++malformed_;
      return;
    }
    ++fused_;
    lastStatusUtime_ = monotonicUtime();
    if (o_.quiet) return;
    std::vector<int32_t> cameras(f.camera_ids,
                                 f.camera_ids + std::clamp<int>(f.num_cameras, 0, 16));
    // A state at its measurement's exposure is compared with the world truth of that instant.
    const WorldTruthEntry* truth =
        (f.flags & lcmt_fused_target::FLAG_PREDICTED) == 0 && f.utime == f.measurement_utime
            ? findWorldTruth(f.utime, f.target_id)
            : nullptr;
    double posErrMm = 0;
    double angErrDeg = 0;
    if (truth != nullptr) {
      const Pose fusedPose = poseOf(f.position_m, f.orientation_wxyz);
      posErrMm = (fusedPose.positionM - truth->pose.positionM).norm() * 1e3;
      angErrDeg = rotationAngleBetween(fusedPose.orientation, truth->pose.orientation) * kRadToDeg;
      if (f.state == lcmt_fused_target::STATE_TRACKING) {
        fusedPosErrorsMm_.push_back(posErrMm);
        fusedAngErrorsDeg_.push_back(angErrDeg);
      }
    }
    if (o_.json) {
      printJson({{"type", "fused"},
                 {"sequence", f.sequence},
                 {"target_id", f.target_id},
                 {"state", fusedStateName(f.state)},
                 {"flags", f.flags},
                 {"utime", f.utime},
                 {"publish_utime", f.publish_utime},
                 {"measurement_camera_id", f.measurement_camera_id},
                 {"position_m", {f.position_m[0], f.position_m[1], f.position_m[2]}},
                 {"orientation_wxyz",
                  {f.orientation_wxyz[0], f.orientation_wxyz[1], f.orientation_wxyz[2],
                   f.orientation_wxyz[3]}},
                 {"velocity_mps", {f.velocity_mps[0], f.velocity_mps[1], f.velocity_mps[2]}},
                 {"position_sigma_m",
                  {std::sqrt(f.pose_covariance[0]), std::sqrt(f.pose_covariance[7]),
                   std::sqrt(f.pose_covariance[14])}},
                 {"camera_ids", cameras},
                 {"error_mm", truth != nullptr ? nlohmann::json(posErrMm) : nlohmann::json()},
                 {"error_deg", truth != nullptr ? nlohmann::json(angErrDeg) : nlohmann::json()}});
    } else {
      const std::string err =
          truth != nullptr ? fmt::format("  err {:7.4f} mm {:6.4f} deg", posErrMm, angErrDeg) : "";
      std::string ids;
      for (const int32_t id : cameras) ids += fmt::format("{}{}", ids.empty() ? "" : ",", id);
      std::printf(
          "fused   #%-6lld target %d  %-8s world xyz [%8.3f %8.3f %8.3f] mm  v [%7.1f %7.1f "
          "%7.1f] mm/s  sigma %.3f mm  cameras [%s]%s%s\n",
          static_cast<long long>(f.sequence), f.target_id, fusedStateName(f.state),
          f.position_m[0] * 1e3, f.position_m[1] * 1e3, f.position_m[2] * 1e3,
          f.velocity_mps[0] * 1e3, f.velocity_mps[1] * 1e3, f.velocity_mps[2] * 1e3,
          std::sqrt(f.pose_covariance[0] + f.pose_covariance[7] + f.pose_covariance[14]) * 1e3,
          ids.c_str(), err.c_str(),
          (f.flags & lcmt_fused_target::FLAG_STATE_CHANGE) ? "  (state change)" : "");
    }
    std::fflush(stdout);
  }

  // edgetrack-fuser's health: one entry per camera and per target.
  void onFusionStatus(const uint8_t* data, std::size_t size) {
    lcmt_fusion_status s{};
    if (decode(data, size, &s) < 0) {
      ++malformed_;
      return;
    }
    lastStatusUtime_ = monotonicUtime();
    const int cameras = std::clamp<int>(s.num_cameras, 0, lcmt_fusion_status::MAX_CAMERAS);
    const int targets = std::clamp<int>(s.num_targets, 0, lcmt_fusion_status::MAX_TARGETS);
    for (int i = 0; i < cameras; ++i) {
      if (s.clock_valid[i]) clockOffsetsUs_[s.camera_id[i]] = s.clock_offset_us[i];
    }
    if (o_.quiet) return;
    if (o_.json) {
      nlohmann::json cams = nlohmann::json::array();
      for (int i = 0; i < cameras; ++i) {
        cams.push_back({{"camera_id", s.camera_id[i]},
                        {"alive", s.alive[i] != 0},
                        {"camera_state", stateName(s.camera_state[i])},
                        {"since_last_message_us", s.since_last_message_us[i]},
                        {"pose_rate_hz", s.pose_rate_hz[i]},
                        {"clock_valid", s.clock_valid[i] != 0},
                        {"clock_offset_us", s.clock_offset_us[i]},
                        {"clock_uncertainty_us", s.clock_uncertainty_us[i]},
                        {"clock_drift_ppm", s.clock_drift_ppm[i]},
                        {"clock_steps", s.clock_steps[i]},
                        {"latency_mean_us", s.latency_mean_us[i]},
                        {"latency_max_us", s.latency_max_us[i]},
                        {"accepted", s.measurements_accepted[i]},
                        {"rejected", s.measurements_rejected[i]},
                        {"out_of_sequence", s.measurements_out_of_sequence[i]},
                        {"too_late", s.measurements_too_late[i]},
                        {"no_clock", s.measurements_no_clock[i]}});
      }
      nlohmann::json tgts = nlohmann::json::array();
      for (int i = 0; i < targets; ++i) {
        tgts.push_back({{"target_id", s.target_id[i]},
                        {"state", fusedStateName(s.target_state[i])},
                        {"since_last_measurement_us", s.since_last_measurement_us[i]},
                        {"num_cameras", s.target_num_cameras[i]}});
      }
      printJson({{"type", "fusion_status"},
                 {"sequence", s.sequence},
                 {"utime", s.utime},
                 {"cameras", cams},
                 {"targets", tgts},
                 {"malformed_messages", s.malformed_messages},
                 {"unknown_camera_messages", s.unknown_camera_messages},
                 {"publish_failures", s.publish_failures}});
    } else {
      std::string line;
      for (int i = 0; i < cameras; ++i) {
        line += fmt::format(
            "  camera {} {} {:.1f} Hz clock {}{:.0f}+-{:.0f} us latency {:.2f} ms accepted {} "
            "rejected {} late {}",
            s.camera_id[i], s.alive[i] ? "alive" : "DEAD", s.pose_rate_hz[i],
            s.clock_valid[i] ? "" : "(not yet) ", s.clock_offset_us[i], s.clock_uncertainty_us[i],
            s.latency_mean_us[i] / 1e3, s.measurements_accepted[i], s.measurements_rejected[i],
            s.measurements_too_late[i]);
      }
      for (int i = 0; i < targets; ++i) {
        line += fmt::format("  target {} {} ({} cameras)", s.target_id[i],
                            fusedStateName(s.target_state[i]), s.target_num_cameras[i]);
      }
      std::printf("fusion %s  malformed %lld\n", line.c_str(),
                  static_cast<long long>(s.malformed_messages));
    }
    std::fflush(stdout);
  }

  void onPose(const uint8_t* data, std::size_t size) {
    const int64_t now = monotonicUtime();
    lcmt_pose p{};
    if (decode(data, size, &p) < 0) {
      ++malformed_;
      return;
    }
    ++poses_;
    if (firstUtime_ == 0) firstUtime_ = now;
    lastUtime_ = now;
    lastPoseUtime_ = now;
    arrivals_[arrivalNext_++ % arrivals_.size()] = now;
    // Both stamps are CLOCK_MONOTONIC of one host: valid when monitor and daemon share it.
    const double latencyMs = (now - p.available_utime) / 1e3;
    latenciesMs_.push_back(latencyMs);

    const Pose measured = poseOf(p.position_m, p.orientation_wxyz);
    const RollPitchYaw rpy = rollPitchYawFromOrientation(measured.orientation);
    const TruthEntry* truth = findTruth(p.sequence, p.target_id);
    double posErrMm = NAN;
    double angErrDeg = NAN;
    if (truth != nullptr) {
      posErrMm = (measured.positionM - truth->pose.positionM).norm() * 1e3;
      angErrDeg = rotationAngleBetween(measured.orientation, truth->pose.orientation) * kRadToDeg;
      posErrorsMm_.push_back(posErrMm);
      angErrorsDeg_.push_back(angErrDeg);
    }
    if (o_.quiet) return;
    if (o_.json) {
      nlohmann::json line = {{"type", "pose"},
                             {"sequence", p.sequence},
                             {"target_id", p.target_id},
                             {"position_m", {p.position_m[0], p.position_m[1], p.position_m[2]}},
                             {"orientation_wxyz",
                              {p.orientation_wxyz[0], p.orientation_wxyz[1], p.orientation_wxyz[2],
                               p.orientation_wxyz[3]}},
                             {"reprojection_px", p.reprojection_error_px},
                             {"corner_count", p.corner_count},
                             {"flags", p.flags},
                             {"latency_ms", latencyMs},
                             {"rate_hz", rateHz()}};
      if (truth != nullptr) {
        line["position_error_mm"] = posErrMm;
        line["angle_error_deg"] = angErrDeg;
      }
      printJson(line);
    } else {
      std::string err = truth != nullptr
                            ? fmt::format("err {:7.4f} mm {:6.4f} deg", posErrMm, angErrDeg)
                            : std::string("err (no truth)");
      std::printf(
          "pose    #%-6lld target %d  xyz [%8.3f %8.3f %8.3f] mm  rpy [%7.2f %6.2f %6.2f] deg  "
          "reproj %.4f px  %s  latency %6.2f ms  %5.1f Hz\n",
          static_cast<long long>(p.sequence), p.target_id, p.position_m[0] * 1e3,
          p.position_m[1] * 1e3, p.position_m[2] * 1e3, rpy.rollRad * kRadToDeg,
          rpy.pitchRad * kRadToDeg, rpy.yawRad * kRadToDeg, p.reprojection_error_px, err.c_str(),
          latencyMs, rateHz());
    }
    std::fflush(stdout);
  }

  double rateHz() const {
    const std::size_t n = std::min<std::size_t>(arrivalNext_, arrivals_.size());
    if (n < 2) return 0;
    const int64_t newest = arrivals_[(arrivalNext_ - 1) % arrivals_.size()];
    const int64_t oldest = arrivals_[(arrivalNext_ - n) % arrivals_.size()];
    return newest > oldest ? (n - 1) * 1e6 / static_cast<double>(newest - oldest) : 0;
  }

  int summarise() const {
    const double maxPos =
        posErrorsMm_.empty() ? 0 : *std::max_element(posErrorsMm_.begin(), posErrorsMm_.end());
    const double maxAng =
        angErrorsDeg_.empty() ? 0 : *std::max_element(angErrorsDeg_.begin(), angErrorsDeg_.end());
    double rmsPos = 0;
    for (double e : posErrorsMm_) rmsPos += e * e;
    rmsPos = posErrorsMm_.empty() ? 0 : std::sqrt(rmsPos / posErrorsMm_.size());
    double fusedRms = 0;
    for (double e : fusedPosErrorsMm_) fusedRms += e * e;
    fusedRms = fusedPosErrorsMm_.empty() ? 0 : std::sqrt(fusedRms / fusedPosErrorsMm_.size());
    const double fusedMax = fusedPosErrorsMm_.empty() ? 0
                                                      : *std::max_element(fusedPosErrorsMm_.begin(),
                                                                          fusedPosErrorsMm_.end());
    const double fusedAngMax =
        fusedAngErrorsDeg_.empty()
            ? 0
            : *std::max_element(fusedAngErrorsDeg_.begin(), fusedAngErrorsDeg_.end());
    const double seconds = lastUtime_ > firstUtime_ ? (lastUtime_ - firstUtime_) / 1e6 : 0;
    const double rate = seconds > 0 ? (poses_ - 1) / seconds : 0;

    std::vector<std::string> failures;
    if (poses_ < o_.minPoses) failures.push_back(fmt::format("{} poses < {}", poses_, o_.minPoses));
    const bool checking = o_.checkPositionMm >= 0 || o_.checkAngleDeg >= 0;
    if (checking && posErrorsMm_.empty())
      failures.push_back("no pose could be matched to ground truth");
    if (o_.checkPositionMm >= 0 && maxPos > o_.checkPositionMm) {
      failures.push_back(
          fmt::format("max position error {:.4f} mm > {} mm", maxPos, o_.checkPositionMm));
    }
    if (o_.checkAngleDeg >= 0 && maxAng > o_.checkAngleDeg) {
      failures.push_back(
          fmt::format("max angle error {:.4f} deg > {} deg", maxAng, o_.checkAngleDeg));
    }
    if (o_.json) {
      printJson({{"type", "summary"},
                 {"poses", poses_},
                 {"matched", posErrorsMm_.size()},
                 {"rate_hz", rate},
                 {"latency_p50_ms", percentile(latenciesMs_, 50)},
                 {"latency_p99_ms", percentile(latenciesMs_, 99)},
                 {"latency_max_ms", percentile(latenciesMs_, 100)},
                 {"position_error_rms_mm", rmsPos},
                 {"position_error_max_mm", maxPos},
                 {"angle_error_max_deg", maxAng},
                 {"fused", fused_},
                 {"fused_matched", fusedPosErrorsMm_.size()},
                 {"fused_position_error_rms_mm", fusedRms},
                 {"fused_position_error_max_mm", fusedMax},
                 {"fused_angle_error_max_deg", fusedAngMax},
                 {"malformed", malformed_},
                 {"ok", failures.empty()}});
    } else {
      std::printf(
          "summary %ld poses (%zu with ground truth) at %.1f Hz; latency frame->received p50 %.2f "
          "ms p99 %.2f ms max %.2f ms; position error rms %.4f mm max %.4f mm; angle error max "
          "%.4f deg; %ld malformed messages\n",
          poses_, posErrorsMm_.size(), rate, percentile(latenciesMs_, 50),
          percentile(latenciesMs_, 99), percentile(latenciesMs_, 100), rmsPos, maxPos, maxAng,
          malformed_);
      if (!o_.worldTruthChannel.empty()) {
        std::printf(
            "fused   %ld fused targets (%zu tracking with world truth); position error rms %.4f "
            "mm max %.4f mm; angle error max %.4f deg\n",
            fused_, fusedPosErrorsMm_.size(), fusedRms, fusedMax, fusedAngMax);
      }
    }
    for (const std::string& f : failures)
      std::fprintf(stderr, "edgetrack monitor: check failed: %s\n", f.c_str());
    std::fflush(stdout);
    return failures.empty() ? kExitOk : kExitRuntime;
  }

  MonitorOptions o_;
  long poses_ = 0;
  long fused_ = 0;
  long malformed_ = 0;
  int64_t firstUtime_ = 0;
  int64_t lastUtime_ = 0;
  int64_t lastPoseUtime_ = 0;
  int64_t lastStatusUtime_ = 0;
  bool warnedSilence_ = false;
  std::array<TruthEntry, 256> truths_{};
  std::size_t truthNext_ = 0;
  std::array<int64_t, 32> arrivals_{};
  std::size_t arrivalNext_ = 0;
  std::vector<double> latenciesMs_;
  std::vector<double> posErrorsMm_;
  std::vector<double> angErrorsDeg_;
  std::array<WorldTruthEntry, 256> worldTruths_{};
  std::size_t worldTruthNext_ = 0;
  std::map<int32_t, double> clockOffsetsUs_;  ///< camera id -> master minus host, microseconds
  std::vector<double> fusedPosErrorsMm_;
  std::vector<double> fusedAngErrorsDeg_;
};

}  // namespace

CommandRunner addMonitorCommand(CLI::App& app) {
  auto options = std::make_shared<MonitorOptions>();
  CLI::App* sub = app.add_subcommand("monitor",
                                     "subscribe to edgetrackd and print poses, rate, "
                                     "latency and the error against ground truth");
  sub->add_option("--url", options->url,
                  fmt::format("LCM URL (default: $LCM_DEFAULT_URL, else {})", kDefaultUrl));
  sub->add_option("--pose-channel", options->poseChannel)->capture_default_str();
  sub->add_option("--status-channel", options->statusChannel)->capture_default_str();
  sub->add_option("--truth-channel", options->truthChannel)->capture_default_str();
  sub->add_option("--fused-channel", options->fusedChannel, "edgetrack-fuser's fused targets")
      ->capture_default_str();
  sub->add_option("--fusion-status-channel", options->fusionStatusChannel,
                  "edgetrack-fuser's status")
      ->capture_default_str();
  sub->add_option("--world-truth-channel", options->worldTruthChannel,
                  "world-frame truth of a synthetic camera placed in a world ([lcm] "
                  "world_truth_channel): fused targets get their error against it");
  sub->add_option("-n,--count", options->count, "exit after this many poses (0: never)");
  sub->add_option("--timeout", options->timeoutS, "exit after this many seconds (0: never)");
  sub->add_flag("--json", options->json, "one JSON object per line");
  sub->add_flag("-q,--quiet", options->quiet, "print the summary only");
  sub->add_option("--check-position-mm", options->checkPositionMm,
                  "exit non-zero if a pose's position error against ground truth exceeds this");
  sub->add_option("--check-angle-deg", options->checkAngleDeg,
                  "exit non-zero if a pose's orientation error against ground truth exceeds this");
  sub->add_option("--min-poses", options->minPoses, "exit non-zero if fewer poses arrived");
  return [options] { return Monitor(*options).run(); };
}

}  // namespace edgetrack
