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
#include <utility>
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
#include "transport/latency_stats.h"
#include "transport/lcm_url.h"
#include "transport/message_source.h"
#include "transport/status_names.h"

namespace edgetrack {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// The daemon's default [lcm] url, used when neither --url nor $LCM_DEFAULT_URL says otherwise.
constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";
// A daemon publishes status every second and poses at the frame rate: this long without a word
// means the monitor is listening in the wrong place (or nothing runs), which is worth saying.
constexpr int64_t kSilenceWarningUs = 3'000'000;
// Poses outside these bounds are not a measurement of anything in front of a camera: counted as
// implausible and kept out of every statistic.
constexpr double kMaxRangeM = 100.0;
// A pose published this long after its exposure describes the past (a replay, a stuck clock).
constexpr int64_t kStaleExposureUs = 1'000'000;
// A camera's stream that has been silent this long may start again from a lower sequence (a
// restarted daemon) or from another socket without that counting as a second source.
constexpr int64_t kRestartAfterUs = 2'000'000;
// Cameras tracked at once; poses of further camera ids are counted, not tracked.
constexpr std::size_t kMaxCameras = 64;
// Warnings of one kind printed on stderr before the rest are only counted.
constexpr int kMaxWarnings = 5;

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

// Constant memory, however many samples: the count, the root mean square and the largest.
struct ErrorStats {
  uint64_t count = 0;
  double sumSquares = 0;
  double largest = 0;
  void add(double e) {
    ++count;
    sumSquares += e * e;
    largest = std::max(largest, e);
  }
  double rms() const { return count > 0 ? std::sqrt(sumSquares / static_cast<double>(count)) : 0; }
};

// Why a decoded pose cannot be a measurement (decode() has checked it is finite with a unit
// quaternion), or nullptr.
const char* implausible(const lcmt_pose& p) {
  if (!(p.position_m[2] > 0)) return "behind the camera (z <= 0)";
  const double range =
      std::sqrt(p.position_m[0] * p.position_m[0] + p.position_m[1] * p.position_m[1] +
                p.position_m[2] * p.position_m[2]);
  if (!(range < kMaxRangeM)) return "farther than 100 m";
  return nullptr;
}

std::string senderName(uint64_t sender) {
  if (sender == 0) return "an unknown sender";
  const auto a = static_cast<uint32_t>(sender >> 16);
  return fmt::format("{}.{}.{}.{}:{}", a >> 24, (a >> 16) & 255, (a >> 8) & 255, a & 255,
                     sender & 0xFFFF);
}

class Monitor {
 public:
  explicit Monitor(const MonitorOptions& options) : o_(options) { cameras_.reserve(kMaxCameras); }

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
    // udpm:// is received by our own checked parser (transport/udpm_receiver.h), never liblcm's.
    auto bus = openMessageSource(o_.url, &error);
    if (!bus) {
      std::fprintf(stderr, "edgetrack monitor: LCM: %s\n", error.c_str());
      return kExitRuntime;
    }
    source_ = bus.get();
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
    transport_ = bus->receiveStats();
    source_ = nullptr;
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
        fusedPosErrorsMm_.add(posErrMm);
        fusedAngErrorsDeg_.add(angErrDeg);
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
    lastPoseUtime_ = now;
    if (!admit(p, now)) return;
    ++poses_;
    if (firstUtime_ == 0) firstUtime_ = now;
    lastUtime_ = now;
    arrivals_[arrivalNext_++ % arrivals_.size()] = now;
    // Both stamps are CLOCK_MONOTONIC of one host: valid when monitor and daemon share it.
    const double latencyMs = (now - p.available_utime) / 1e3;
    latencies_.record(now - p.available_utime);

    const Pose measured = poseOf(p.position_m, p.orientation_wxyz);
    const RollPitchYaw rpy = rollPitchYawFromOrientation(measured.orientation);
    const TruthEntry* truth = findTruth(p.sequence, p.target_id);
    double posErrMm = NAN;
    double angErrDeg = NAN;
    if (truth != nullptr) {
      posErrMm = (measured.positionM - truth->pose.positionM).norm() * 1e3;
      angErrDeg = rotationAngleBetween(measured.orientation, truth->pose.orientation) * kRadToDeg;
      posErrorsMm_.add(posErrMm);
      angErrorsDeg_.add(angErrDeg);
    }
    if (o_.quiet) return;
    if (o_.json) {
      nlohmann::json line = {{"type", "pose"},
                             {"camera_id", p.camera_id},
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
          "pose    camera %d #%-6lld target %d  xyz [%8.3f %8.3f %8.3f] mm  rpy [%7.2f %6.2f "
          "%6.2f] deg  "
          "reproj %.4f px  %s  latency %6.2f ms  %5.1f Hz\n",
          p.camera_id, static_cast<long long>(p.sequence), p.target_id, p.position_m[0] * 1e3,
          p.position_m[1] * 1e3, p.position_m[2] * 1e3, rpy.rollRad * kRadToDeg,
          rpy.pitchRad * kRadToDeg, rpy.yawRad * kRadToDeg, p.reprojection_error_px, err.c_str(),
          latencyMs, rateHz());
    }
    std::fflush(stdout);
  }

  // One camera's poses of one target as the monitor has seen them (a frame with two targets has
  // two poses of one sequence number).
  struct CameraTrack {
    int32_t cameraId = 0;
    int32_t targetId = 0;
    uint64_t sender = 0;           // the socket whose poses are used (0: unknown)
    int64_t lastSequence = -1;     // of the latest pose used
    int64_t lastPublishUtime = 0;  // its publish_utime: one publisher's only grows
    int64_t lastHeardUtime = 0;    // monitor's clock, latest pose used
    long accepted = 0;
    long lost = 0;         // sequence numbers skipped: lost, or frames without the target
    long backwards = 0;    // sequence not above the latest used (repeat or reorder)
    long otherSource = 0;  // from a second socket while the first publishes
    long stale = 0;        // exposure too long before publication
    long restarts = 0;     // lower sequence or new socket after a silence
    bool warnedOtherSource = false;
    bool warnedLoss = false;
  };

  CameraTrack* track(int32_t cameraId, int32_t targetId) {
    for (CameraTrack& c : cameras_) {
      if (c.cameraId == cameraId && c.targetId == targetId) return &c;
    }
    if (cameras_.size() >= kMaxCameras) return nullptr;
    cameras_.push_back(CameraTrack{});
    cameras_.back().cameraId = cameraId;
    cameras_.back().targetId = targetId;
    return &cameras_.back();
  }

  // printf-style warning on stderr, the first kMaxWarnings of each counter only.
  template <typename... Args>
  void warn(long count, fmt::format_string<Args...> format, Args&&... args) {
    if (count > kMaxWarnings) return;
    std::fprintf(stderr, "edgetrack monitor: %s%s\n",
                 fmt::format(format, std::forward<Args>(args)...).c_str(),
                 count == kMaxWarnings ? " (further ones only counted)" : "");
  }

  // Whether a decoded pose is one to show and count: plausible, from the camera's one source, in
  // sequence, fresh. Everything refused is counted (and the first few said on stderr).
  bool admit(const lcmt_pose& p, int64_t now) {
    if (const char* why = implausible(p)) {
      ++implausible_;
      warn(implausible_, "camera {} pose #{} refused: {} (xyz [{:g} {:g} {:g}] m)", p.camera_id,
           p.sequence, why, p.position_m[0], p.position_m[1], p.position_m[2]);
      return false;
    }
    CameraTrack* cam = track(p.camera_id, p.target_id);
    if (cam == nullptr) {
      ++untrackedCameras_;
      return false;
    }
    const uint64_t sender = source_ != nullptr ? source_->currentSender() : 0;
    const bool silent = cam->lastSequence >= 0 && now - cam->lastHeardUtime > kRestartAfterUs;
    if (cam->lastSequence < 0 || silent) {
      if (silent) ++cam->restarts;
      cam->sender = sender;
      cam->lastSequence = p.sequence - 1;
      cam->lastPublishUtime = p.publish_utime;
    } else if (sender != cam->sender) {
      ++cam->otherSource;
      if (!cam->warnedOtherSource) {
        cam->warnedOtherSource = true;
        std::fprintf(stderr,
                     "edgetrack monitor: WARNING: camera %d: poses from a second sender %s while "
                     "%s publishes: two publishers use camera id %d (a misconfigured daemon, or "
                     "someone spoofing it); the second one's poses are not used\n",
                     p.camera_id, senderName(sender).c_str(), senderName(cam->sender).c_str(),
                     p.camera_id);
      }
      return false;
    }
    if (p.sequence > cam->lastSequence && p.publish_utime < cam->lastPublishUtime) {
      // Sequences that still grow but a publish clock that goes back: two hosts' clocks
      // interleaved under one camera id.
      ++cam->backwards;
      ++backwards_;
      warn(backwards_,
           "WARNING: camera {}: pose #{} published {} us before the one before it (two "
           "publishers with camera id {} interleaved?); not used",
           p.camera_id, p.sequence, cam->lastPublishUtime - p.publish_utime, p.camera_id);
      return false;
    }
    if (p.sequence <= cam->lastSequence) {
      ++cam->backwards;
      ++backwards_;
      warn(backwards_,
           "WARNING: camera {}: sequence went back from {} to {} (a second publisher with camera "
           "id {} on one socket, or a replay); not used",
           p.camera_id, cam->lastSequence, p.sequence, p.camera_id);
      return false;
    }
    const int64_t exposureAge = p.publish_utime - p.exposure_utime;
    if (exposureAge > kStaleExposureUs || p.available_utime < p.exposure_utime ||
        p.publish_utime < p.available_utime) {
      ++cam->stale;
      ++stale_;
      warn(stale_,
           "camera {} pose #{} refused: exposure {} us, available {} us, published {} us: stale or "
           "out of order",
           p.camera_id, p.sequence, p.exposure_utime, p.available_utime, p.publish_utime);
      cam->lastSequence = p.sequence;
      cam->lastPublishUtime = p.publish_utime;
      cam->lastHeardUtime = now;
      return false;
    }
    cam->lost += p.sequence - cam->lastSequence - 1;
    cam->lastSequence = p.sequence;
    cam->lastPublishUtime = p.publish_utime;
    cam->lastHeardUtime = now;
    ++cam->accepted;
    if (!cam->warnedLoss && cam->lost >= 10 && cam->lost > cam->accepted) {
      cam->warnedLoss = true;
      std::fprintf(stderr,
                   "edgetrack monitor: WARNING: camera %d target %d: %ld of %ld frames have no "
                   "pose (gaps in the sequence): packets lost on the way, or the target mostly "
                   "unseen\n",
                   p.camera_id, p.target_id, cam->lost, cam->lost + cam->accepted);
    }
    return true;
  }

  double rateHz() const {
    const std::size_t n = std::min<std::size_t>(arrivalNext_, arrivals_.size());
    if (n < 2) return 0;
    const int64_t newest = arrivals_[(arrivalNext_ - 1) % arrivals_.size()];
    const int64_t oldest = arrivals_[(arrivalNext_ - n) % arrivals_.size()];
    return newest > oldest ? (n - 1) * 1e6 / static_cast<double>(newest - oldest) : 0;
  }

  int summarise() const {
    const double maxPos = posErrorsMm_.largest;
    const double maxAng = angErrorsDeg_.largest;
    const double rmsPos = posErrorsMm_.rms();
    const double fusedRms = fusedPosErrorsMm_.rms();
    const double fusedMax = fusedPosErrorsMm_.largest;
    const double fusedAngMax = fusedAngErrorsDeg_.largest;
    const double p50 = latencies_.percentile(50) / 1e3;
    const double p99 = latencies_.percentile(99) / 1e3;
    const double pMax = static_cast<double>(latencies_.max()) / 1e3;
    // Datagrams the receiver refused count as malformed as much as messages that did not decode.
    const long malformed =
        malformed_ + static_cast<long>(transport_.malformed + transport_.oversized);
    long lost = 0, otherSource = 0, restarts = 0;
    for (const CameraTrack& c : cameras_) {
      lost += c.lost;
      otherSource += c.otherSource;
      restarts += c.restarts;
    }
    const double seconds = lastUtime_ > firstUtime_ ? (lastUtime_ - firstUtime_) / 1e6 : 0;
    const double rate = seconds > 0 ? (poses_ - 1) / seconds : 0;

    std::vector<std::string> failures;
    if (poses_ < o_.minPoses) failures.push_back(fmt::format("{} poses < {}", poses_, o_.minPoses));
    const bool checking = o_.checkPositionMm >= 0 || o_.checkAngleDeg >= 0;
    if (checking && posErrorsMm_.count == 0)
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
      nlohmann::json cams = nlohmann::json::array();
      for (const CameraTrack& c : cameras_) {
        cams.push_back({{"camera_id", c.cameraId},
                        {"target_id", c.targetId},
                        {"sender", senderName(c.sender)},
                        {"accepted", c.accepted},
                        {"lost", c.lost},
                        {"backwards", c.backwards},
                        {"other_source", c.otherSource},
                        {"stale", c.stale},
                        {"restarts", c.restarts}});
      }
      printJson({{"type", "summary"},
                 {"poses", poses_},
                 {"matched", posErrorsMm_.count},
                 {"rate_hz", rate},
                 {"latency_p50_ms", p50},
                 {"latency_p99_ms", p99},
                 {"latency_max_ms", pMax},
                 {"latency_negative", latencies_.negativeCount()},
                 {"position_error_rms_mm", rmsPos},
                 {"position_error_max_mm", maxPos},
                 {"angle_error_max_deg", maxAng},
                 {"fused", fused_},
                 {"fused_matched", fusedPosErrorsMm_.count},
                 {"fused_position_error_rms_mm", fusedRms},
                 {"fused_position_error_max_mm", fusedMax},
                 {"fused_angle_error_max_deg", fusedAngMax},
                 {"malformed", malformed},
                 {"malformed_messages", malformed_},
                 {"malformed_datagrams", transport_.malformed},
                 {"oversized_messages", transport_.oversized},
                 {"fragments_dropped", transport_.fragmentsDropped},
                 {"implausible", implausible_},
                 {"backwards", backwards_},
                 {"other_source", otherSource},
                 {"stale", stale_},
                 {"lost", lost},
                 {"restarts", restarts},
                 {"untracked", untrackedCameras_},
                 {"cameras", cams},
                 {"ok", failures.empty()}});
    } else {
      std::printf(
          "summary %ld poses (%zu with ground truth) at %.1f Hz; latency frame->received p50 %.2f "
          "ms p99 %.2f ms max %.2f ms; position error rms %.4f mm max %.4f mm; angle error max "
          "%.4f deg; %ld malformed messages\n",
          poses_, static_cast<std::size_t>(posErrorsMm_.count), rate, p50, p99, pMax, rmsPos,
          maxPos, maxAng, malformed);
      std::printf(
          "refused %ld implausible, %ld backwards, %ld from a second source, %ld stale; %ld "
          "sequence gaps; %llu malformed datagrams, %llu fragments dropped\n",
          implausible_, backwards_, otherSource, stale_, lost,
          static_cast<unsigned long long>(transport_.malformed + transport_.oversized),
          static_cast<unsigned long long>(transport_.fragmentsDropped));
      for (const CameraTrack& c : cameras_) {
        std::printf(
            "camera  %d target %d from %s: %ld used, %ld gaps, %ld backwards, %ld from a second "
            "source, %ld stale, %ld restarts\n",
            c.cameraId, c.targetId, senderName(c.sender).c_str(), c.accepted, c.lost, c.backwards,
            c.otherSource, c.stale, c.restarts);
      }
      if (!o_.worldTruthChannel.empty()) {
        std::printf(
            "fused   %ld fused targets (%zu tracking with world truth); position error rms %.4f "
            "mm max %.4f mm; angle error max %.4f deg\n",
            fused_, static_cast<std::size_t>(fusedPosErrorsMm_.count), fusedRms, fusedMax,
            fusedAngMax);
      }
    }
    for (const std::string& f : failures)
      std::fprintf(stderr, "edgetrack monitor: check failed: %s\n", f.c_str());
    std::fflush(stdout);
    return failures.empty() ? kExitOk : kExitRuntime;
  }

  MonitorOptions o_;
  ReceiveStats transport_;  // what the receiver refused before any handler saw it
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
  // Fixed memory however long the monitor runs or however fast poses arrive.
  LatencyStats latencies_;  // microseconds, frame available -> received
  ErrorStats posErrorsMm_;
  ErrorStats angErrorsDeg_;
  std::array<WorldTruthEntry, 256> worldTruths_{};
  std::size_t worldTruthNext_ = 0;
  std::map<int32_t, double> clockOffsetsUs_;  ///< camera id -> master minus host, microseconds
  ErrorStats fusedPosErrorsMm_;
  ErrorStats fusedAngErrorsDeg_;
  MessageSource* source_ = nullptr;   // while run() receives, for the sender of a message
  std::vector<CameraTrack> cameras_;  // at most kMaxCameras, reserved in the constructor
  long implausible_ = 0;
  long backwards_ = 0;
  long stale_ = 0;
  long untrackedCameras_ = 0;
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
