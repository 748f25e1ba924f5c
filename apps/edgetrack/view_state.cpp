// SPDX-License-Identifier: Apache-2.0
// What `edgetrack view` knows, in bounded memory, and the JSON its page reads.
#include "apps/edgetrack/view_state.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <nlohmann/json.hpp>

#include "common/pose.h"
#include "transport/status_names.h"

namespace edgetrack {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

const char* kindName(int8_t kind) {
  switch (kind) {
    case lcmt_pose::KIND_CHECKERBOARD:
      return "checkerboard";
    case lcmt_pose::KIND_APRILTAG:
      return "apriltag";
    case lcmt_pose::KIND_TAG_BUNDLE:
      return "tag_bundle";
    default:
      return "unknown";
  }
}

Eigen::Quaterniond quaternionOf(const double wxyz[4]) {
  return Eigen::Quaterniond(wxyz[0], wxyz[1], wxyz[2], wxyz[3]).normalized();
}

// Rounded for the page: JSON numbers of 17 digits make the file three times the size.
double round3(double v) { return std::round(v * 1e3) / 1e3; }

}  // namespace

ViewState::Target* ViewState::targetFor(int32_t id) {
  for (Target& t : targets_) {
    if (t.id == id) return &t;
  }
  if (targets_.size() >= kMaxTargets) {
    ++targetsIgnored_;
    return nullptr;
  }
  targets_.reserve(kMaxTargets);
  targets_.emplace_back();
  targets_.back().id = id;
  std::sort(targets_.begin(), targets_.end(),
            [](const Target& a, const Target& b) { return a.id < b.id; });
  for (Target& t : targets_) {
    if (t.id == id) return &t;
  }
  return nullptr;
}

const ViewState::Truth* ViewState::findTruth(int64_t sequence, int32_t cameraId,
                                             int32_t targetId) const {
  for (const Truth& t : truths_) {
    if (t.sequence == sequence && t.cameraId == cameraId && t.targetId == targetId) return &t;
  }
  return nullptr;
}

void ViewState::onPose(const lcmt_pose& pose, int64_t nowUs) {
  std::lock_guard lock(mutex_);
  Target* t = targetFor(pose.target_id);
  if (t == nullptr) return;
  t->last = pose;
  t->lastUtime = nowUs;
  ++t->poses;
  t->arrivals[t->arrivalsNext++ % t->arrivals.size()] = nowUs;
  t->lastErrMm = t->lastErrDeg = -1;
  if (const Truth* truth = findTruth(pose.sequence, pose.camera_id, pose.target_id)) {
    const Eigen::Vector3d d(pose.position_m[0] - truth->positionM[0],
                            pose.position_m[1] - truth->positionM[1],
                            pose.position_m[2] - truth->positionM[2]);
    t->lastErrMm = d.norm() * 1e3;
    t->lastErrDeg = rotationAngleBetween(quaternionOf(pose.orientation_wxyz),
                                         quaternionOf(truth->orientationWxyz)) *
                    kRadToDeg;
  }
  const bool haveSample = t->historyCount > 0;
  const Sample& previous = t->history[(t->historyNext + kHistorySamples - 1) % kHistorySamples];
  if (haveSample && nowUs - previous.utime < kSampleUs) return;
  Sample& s = t->history[t->historyNext];
  t->historyNext = (t->historyNext + 1) % kHistorySamples;
  t->historyCount = std::min(t->historyCount + 1, kHistorySamples);
  s.utime = nowUs;
  s.xMm = static_cast<float>(pose.position_m[0] * 1e3);
  s.yMm = static_cast<float>(pose.position_m[1] * 1e3);
  s.zMm = static_cast<float>(pose.position_m[2] * 1e3);
  s.errMm = static_cast<float>(t->lastErrMm);
}

void ViewState::onStatus(const lcmt_status& status, int64_t nowUs) {
  std::lock_guard lock(mutex_);
  status_ = status;
  haveStatus_ = true;
  statusUtime_ = nowUs;
  ++statusCount_;
}

void ViewState::onTruth(const lcmt_truth& truth) {
  std::lock_guard lock(mutex_);
  Truth& t = truths_[truthsNext_++ % truths_.size()];
  t.sequence = truth.sequence;
  t.cameraId = truth.camera_id;
  t.targetId = truth.target_id;
  std::copy(truth.position_m, truth.position_m + 3, t.positionM);
  std::copy(truth.orientation_wxyz, truth.orientation_wxyz + 4, t.orientationWxyz);
}

void ViewState::onSnapshot(lcmt_snapshot& snapshot, int64_t nowUs) {
  std::lock_guard lock(mutex_);
  const auto n = static_cast<std::size_t>(std::max(snapshot.jpeg_size, 0));
  jpeg_.assign(reinterpret_cast<const char*>(snapshot.jpeg.data()),
               std::min(n, snapshot.jpeg.size()));
  snapshotWidth_ = snapshot.width;
  snapshotHeight_ = snapshot.height;
  snapshotCameraId_ = snapshot.camera_id;
  snapshotSequence_ = snapshot.sequence;
  snapshotUtime_ = nowUs;
  ++snapshots_;
}

void ViewState::onMalformed(const char* channelKind) {
  std::lock_guard lock(mutex_);
  const std::string_view k(channelKind);
  if (k == "pose") ++malformedPose_;
  if (k == "status") ++malformedStatus_;
  if (k == "truth") ++malformedTruth_;
  if (k == "snapshot") ++malformedSnapshot_;
}

bool ViewState::snapshotJpeg(std::string* jpeg) const {
  std::lock_guard lock(mutex_);
  if (jpeg_.empty()) return false;
  *jpeg = jpeg_;
  return true;
}

std::string ViewState::stateJson(int64_t nowUs) const {
  std::lock_guard lock(mutex_);
  using nlohmann::json;
  json targets = json::array();
  for (const Target& t : targets_) {
    // Poses per second over the arrivals of the last 2 s.
    int recent = 0;
    for (const int64_t a : t.arrivals) {
      if (a > 0 && nowUs - a <= 2'000'000) ++recent;
    }
    const lcmt_pose& p = t.last;
    const Eigen::Vector3d rpy =
        quaternionOf(p.orientation_wxyz).toRotationMatrix().eulerAngles(0, 1, 2) * kRadToDeg;
    json history = {{"t_s", json::array()},
                    {"x_mm", json::array()},
                    {"y_mm", json::array()},
                    {"z_mm", json::array()},
                    {"err_mm", json::array()}};
    for (std::size_t i = 0; i < t.historyCount; ++i) {
      const Sample& s =
          t.history[(t.historyNext + kHistorySamples - t.historyCount + i) % kHistorySamples];
      if (nowUs - s.utime > kHistoryUs) continue;
      history["t_s"].push_back(round3((s.utime - nowUs) * 1e-6));
      history["x_mm"].push_back(round3(s.xMm));
      history["y_mm"].push_back(round3(s.yMm));
      history["z_mm"].push_back(round3(s.zMm));
      history["err_mm"].push_back(s.errMm >= 0 ? json(std::round(s.errMm * 1e4) / 1e4) : json());
    }
    json tags = json::array();
    for (int k = 0; k < std::clamp<int>(p.tag_count, 0, lcmt_pose::MAX_TAGS); ++k) {
      tags.push_back(p.tag_ids[k]);
    }
    targets.push_back({
        {"id", t.id},
        {"kind", kindName(p.target_kind)},
        {"camera_id", p.camera_id},
        {"sequence", p.sequence},
        {"position_mm",
         {round3(p.position_m[0] * 1e3), round3(p.position_m[1] * 1e3),
          round3(p.position_m[2] * 1e3)}},
        {"distance_mm",
         round3(Eigen::Vector3d(p.position_m[0], p.position_m[1], p.position_m[2]).norm() * 1e3)},
        {"rpy_deg", {round3(rpy.x()), round3(rpy.y()), round3(rpy.z())}},
        {"orientation_wxyz",
         {p.orientation_wxyz[0], p.orientation_wxyz[1], p.orientation_wxyz[2],
          p.orientation_wxyz[3]}},
        {"reprojection_px", p.reprojection_error_px},
        {"corners", p.corner_count},
        {"flags", p.flags},
        {"tag_ids", tags},
        {"poses", t.poses},
        {"rate_hz", recent / 2.0},
        {"age_s", round3((nowUs - t.lastUtime) * 1e-6)},
        {"error_mm", t.lastErrMm >= 0 ? json(t.lastErrMm) : json()},
        {"error_deg", t.lastErrDeg >= 0 ? json(t.lastErrDeg) : json()},
        {"history", std::move(history)},
    });
  }
  json status;  // null until the first
  if (haveStatus_) {
    const lcmt_status& s = status_;
    json found = json::array();
    for (int i = 0; i < std::clamp<int>(s.num_targets, 0, lcmt_status::MAX_TARGETS); ++i) {
      found.push_back({{"target_id", s.target_id[i]}, {"found_rate", s.target_found_rate[i]}});
    }
    status = {{"state", stateName(s.state)},
              {"camera_id", s.camera_id},
              {"age_s", round3((nowUs - statusUtime_) * 1e-6)},
              {"frames_received", s.frames_received},
              {"frames_dropped", s.frames_dropped},
              {"frames_errored", s.frames_errored},
              {"poses_published", s.poses_published},
              {"frame_rate_hz", s.frame_rate_hz},
              {"pose_rate_hz", s.pose_rate_hz},
              {"latency_p50_us", s.latency_p50_us},
              {"latency_p99_us", s.latency_p99_us},
              {"latency_max_us", s.latency_max_us},
              {"camera_losses", s.camera_losses},
              {"camera_reopens", s.camera_reopens},
              {"detection_cpu_share", s.detection_cpu_share},
              {"found", std::move(found)}};
  }
  json snapshot = {{"count", snapshots_}};
  if (snapshots_ > 0) {
    snapshot["width"] = snapshotWidth_;
    snapshot["height"] = snapshotHeight_;
    snapshot["camera_id"] = snapshotCameraId_;
    snapshot["sequence"] = snapshotSequence_;
    snapshot["bytes"] = jpeg_.size();
    snapshot["age_s"] = round3((nowUs - snapshotUtime_) * 1e-6);
  }
  return json{{"targets", std::move(targets)},
              {"targets_ignored", targetsIgnored_},
              {"status", std::move(status)},
              {"statuses", statusCount_},
              {"snapshot", std::move(snapshot)},
              {"history_s", kHistoryUs / 1'000'000},
              {"malformed",
               {{"pose", malformedPose_},
                {"status", malformedStatus_},
                {"truth", malformedTruth_},
                {"snapshot", malformedSnapshot_}}}}
      .dump();
}

}  // namespace edgetrack
