// SPDX-License-Identifier: Apache-2.0
// The fuser's core: edge messages in, fused world-frame targets and the fusion status out.
#include "fuser/fusion_core.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>

#include "fusion/extrinsics.h"
#include "transport/decode.h"

namespace edgetrack {
namespace {

constexpr int64_t kNever = std::numeric_limits<int64_t>::min();
constexpr int64_t kFarFuture = std::numeric_limits<int64_t>::max();

static_assert(FuserConfig::kMaxCameras == lcmt_fusion_status::MAX_CAMERAS);
static_assert(FuserConfig::kMaxCameras == lcmt_fused_target::MAX_CAMERAS);
static_assert(FuserConfig::kMaxTargets == lcmt_fusion_status::MAX_TARGETS);

int8_t wireState(TrackStatus s) {
  switch (s) {
    case TrackStatus::kAcquired:
      return lcmt_fused_target::STATE_ACQUIRED;
    case TrackStatus::kTracking:
      return lcmt_fused_target::STATE_TRACKING;
    case TrackStatus::kCoasting:
      return lcmt_fused_target::STATE_COASTING;
    case TrackStatus::kLost:
      return lcmt_fused_target::STATE_LOST;
    case TrackStatus::kNone:
      break;
  }
  return 0;
}

template <typename Message>
std::vector<uint8_t> bufferFor() {
  // Every field is fixed-size, so a default message has the size of every message of the type.
  return std::vector<uint8_t>(static_cast<std::size_t>(Message{}.getEncodedSize()));
}

}  // namespace

struct FusionCore::Camera {
  Camera(const FuserCameraConfig& c, const ClockSyncOptions& clockOptions)
      : id(c.cameraId), extrinsics(c.extrinsics), clock(clockOptions) {}

  int32_t id;
  Extrinsics extrinsics;
  ClockSync clock;
  bool heard = false;
  int64_t lastMessageUtime = 0;
  bool alive = false;  // as last reported
  int8_t edgeState = 0;
  FuserCameraCounters counters;
  // The current status interval.
  int64_t intervalPoses = 0;
  int32_t latencyCount = 0;
  double latencySumUs = 0;
  int64_t latencyMaxUs = 0;
  // The latest sequence used per target (the first targetSequences entries), and when.
  struct TargetSequence {
    int32_t targetId = 0;
    int64_t sequence = 0;
    int64_t masterUtime = 0;
  };
  std::array<TargetSequence, FuserConfig::kMaxTargets> sequences{};
  int targetSequences = 0;
  // A status period longer than the dead timeout: warned once.
  bool slowStatusSeen = false;
  bool slowStatusTaken = false;
};

struct FusionCore::Target {
  explicit Target(const PoseFilterOptions& options) : filter(options) {}

  int32_t id = -1;
  PoseFilter filter;
  int8_t publishedState = 0;  // the lcmt state of the latest message about it
  // Per camera (configuration order): the master exposure of its latest accepted measurement of
  // the current track.
  std::array<int64_t, FuserConfig::kMaxCameras> lastAcceptedUtime{};
};

struct FusionCore::InputChannel {
  std::string name;
  bool pose = false;  // else status
  std::array<int, FuserConfig::kMaxCameras> cameras{};
  int count = 0;
};

FusionCore::FusionCore(const FuserConfig& config, MessageBus& bus)
    : config_(config),
      bus_(bus),
      fusedBuffer_(bufferFor<lcmt_fused_target>()),
      predictedBuffer_(bufferFor<lcmt_fused_target>()),
      statusBuffer_(bufferFor<lcmt_fusion_status>()) {
  cameras_.reserve(config_.cameras.size());
  for (const FuserCameraConfig& c : config_.cameras) cameras_.emplace_back(c, config_.clock);
  const auto addInput = [&](const std::string& name, bool pose, int camera) {
    for (InputChannel& in : inputs_) {
      if (in.name == name) {
        in.cameras[static_cast<std::size_t>(in.count++)] = camera;
        return;
      }
    }
    InputChannel in;
    in.name = name;
    in.pose = pose;
    in.cameras[0] = camera;
    in.count = 1;
    inputs_.push_back(in);
    inputChannelNames_.push_back(name);
  };
  for (std::size_t i = 0; i < config_.cameras.size(); ++i) {
    addInput(config_.cameras[i].poseChannel, true, static_cast<int>(i));
    addInput(config_.cameras[i].statusChannel, false, static_cast<int>(i));
  }
  targets_.assign(FuserConfig::kMaxTargets, Target(config_.filter));
  statusPeriodUs_ = std::max<int64_t>(1, std::llround(config_.statusPeriodS * 1e6));
  predictedPeriodUs_ = std::max<int64_t>(1, std::llround(1e6 / config_.predictedRateHz));
  cameraTimeoutUs_ = std::max<int64_t>(1, std::llround(config_.cameraTimeoutS * 1e6));
}

FusionCore::~FusionCore() = default;

int FusionCore::cameraCount() const { return static_cast<int>(cameras_.size()); }

int32_t FusionCore::cameraId(int camera) const {
  return cameras_[static_cast<std::size_t>(camera)].id;
}

bool FusionCore::cameraAlive(int camera, int64_t masterUtime) const {
  const Camera& c = cameras_[static_cast<std::size_t>(camera)];
  return c.heard && masterUtime - c.lastMessageUtime <= cameraTimeoutUs_;
}

const FuserCameraCounters& FusionCore::cameraCounters(int camera) const {
  return cameras_[static_cast<std::size_t>(camera)].counters;
}

const ClockSync& FusionCore::cameraClock(int camera) const {
  return cameras_[static_cast<std::size_t>(camera)].clock;
}

const PoseFilter* FusionCore::targetFilter(int32_t targetId) const {
  for (int i = 0; i < targetCount_; ++i) {
    if (targets_[static_cast<std::size_t>(i)].id == targetId)
      return &targets_[static_cast<std::size_t>(i)].filter;
  }
  return nullptr;
}

int FusionCore::takeSlowStatusWarning() {
  for (Camera& c : cameras_) {
    if (c.slowStatusSeen && !c.slowStatusTaken) {
      c.slowStatusTaken = true;
      return c.id;
    }
  }
  return -1;
}

FusionCore::Camera* FusionCore::findCamera(const InputChannel& in, int32_t id) {
  for (int k = 0; k < in.count; ++k) {
    Camera& c = cameras_[static_cast<std::size_t>(in.cameras[static_cast<std::size_t>(k)])];
    if (c.id == id) return &c;
  }
  return nullptr;
}

FusionCore::Target* FusionCore::findOrAddTarget(int32_t id) {
  for (int i = 0; i < targetCount_; ++i) {
    if (targets_[static_cast<std::size_t>(i)].id == id)
      return &targets_[static_cast<std::size_t>(i)];
  }
  if (targetCount_ == FuserConfig::kMaxTargets) return nullptr;
  Target& t = targets_[static_cast<std::size_t>(targetCount_++)];
  t.id = id;
  t.lastAcceptedUtime.fill(kNever);
  return &t;
}

void FusionCore::onMessage(const char* channel, const uint8_t* data, std::size_t size,
                           int64_t masterUtime) {
  if (channel == nullptr) return;
  for (const InputChannel& in : inputs_) {
    if (std::strcmp(in.name.c_str(), channel) != 0) continue;
    const int rc = in.pose ? decode(data, size, &pose_) : decode(data, size, &status_);
    if (rc < 0) {
      ++malformed_;
      return;
    }
    Camera* cam = findCamera(in, in.pose ? pose_.camera_id : status_.camera_id);
    if (cam == nullptr) {
      ++unknownCamera_;
      return;
    }
    cam->heard = true;
    cam->lastMessageUtime = masterUtime;
    if (in.pose) {
      onPose(*cam, masterUtime);
    } else {
      onStatus(*cam, masterUtime);
    }
    return;
  }
}

void FusionCore::onStatus(Camera& cam, int64_t masterUtime) {
  ++cam.counters.statuses;
  cam.edgeState = status_.state;
  if (status_.interval_us > cameraTimeoutUs_) cam.slowStatusSeen = true;
  cam.clock.addSample(ClockSample{status_.utime, status_.wall_utime, masterUtime});
}

// Refuses, before the clock or a filter sees it, a pose too far to be a measurement or that
// repeats or goes back in its camera's sequence for the target. LCM has no authentication: these
// are what a second publisher using the camera's id most often shows.
bool FusionCore::admitPose(Camera& cam, int64_t masterUtime) {
  const double* p = pose_.position_m;
  const double range = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  // Range only, not z > 0: the fuser trusts the extrinsics it is given, whatever side they put a
  // target on.
  if (!(range < kMaxPoseRangeM)) {
    ++cam.counters.implausible;
    return false;
  }
  Camera::TargetSequence* seq = nullptr;
  for (int i = 0; i < cam.targetSequences; ++i) {
    if (cam.sequences[static_cast<std::size_t>(i)].targetId == pose_.target_id) {
      seq = &cam.sequences[static_cast<std::size_t>(i)];
    }
  }
  if (seq == nullptr) {
    if (cam.targetSequences == FuserConfig::kMaxTargets) return true;  // the filter counts these
    seq = &cam.sequences[static_cast<std::size_t>(cam.targetSequences++)];
    seq->targetId = pose_.target_id;
  } else if (pose_.sequence <= seq->sequence &&
             masterUtime - seq->masterUtime <= cameraTimeoutUs_) {
    ++cam.counters.sequenceBackwards;
    return false;
  }
  seq->sequence = pose_.sequence;
  seq->masterUtime = masterUtime;
  return true;
}

void FusionCore::onPose(Camera& cam, int64_t masterUtime) {
  ++cam.counters.poses;
  if (!admitPose(cam, masterUtime)) return;
  ++cam.intervalPoses;
  const ClockSampleOutcome clock =
      cam.clock.addSample(ClockSample{pose_.publish_utime, pose_.publish_wall_utime, masterUtime});
  // A sample held as a possible step puts the whole estimate in doubt; after a step the window
  // starts again and is not valid until it has enough samples.
  if (clock == ClockSampleOutcome::kHeld || !cam.clock.estimate().valid) {
    ++cam.counters.noClock;
    return;
  }
  const int64_t exposureUtime = cam.clock.toMasterUtime(pose_.exposure_utime);
  const int64_t latencyUs = masterUtime - exposureUtime;
  ++cam.latencyCount;
  cam.latencySumUs += static_cast<double>(latencyUs);
  cam.latencyMaxUs = std::max(cam.latencyMaxUs, latencyUs);

  Pose cameraFromTarget;
  cameraFromTarget.positionM =
      Eigen::Vector3d(pose_.position_m[0], pose_.position_m[1], pose_.position_m[2]);
  cameraFromTarget.orientation =
      Eigen::Quaterniond(pose_.orientation_wxyz[0], pose_.orientation_wxyz[1],
                         pose_.orientation_wxyz[2], pose_.orientation_wxyz[3])
          .normalized();
  Matrix6d c;
  const bool assigned = pose_.covariance_valid == 0;
  if (assigned) {
    c.setZero();
    const double p = config_.defaultPositionSigmaM * config_.defaultPositionSigmaM;
    const double r = config_.defaultRotationSigmaRad * config_.defaultRotationSigmaRad;
    c.diagonal() << p, p, p, r, r, r;
  } else {
    for (int i = 0; i < 6; ++i) {
      for (int j = 0; j < 6; ++j) c(i, j) = pose_.covariance[i * 6 + j];
    }
    // The wire's matrix is symmetric to rounding; the filter wants it exactly.
    c = (0.5 * (c + c.transpose())).eval();
  }
  const double fp = config_.floorPositionSigmaM * config_.floorPositionSigmaM;
  const double fr = config_.floorRotationSigmaRad * config_.floorRotationSigmaRad;
  c.diagonal().head<3>().array() += fp;
  c.diagonal().tail<3>().array() += fr;
  const PoseWithCovariance world = toWorld(cam.extrinsics, cameraFromTarget, c);

  Target* t = findOrAddTarget(pose_.target_id);
  if (t == nullptr) {
    ++targetOverflow_;
    return;
  }
  WorldMeasurement m;
  m.exposureUtime = exposureUtime;
  m.pose = world.pose;
  m.covariance = world.covariance;
  m.cameraId = cam.id;
  const int64_t outOfSequenceBefore = t->filter.outOfSequenceCount();
  const MeasurementOutcome outcome = t->filter.addMeasurement(m);
  const bool outOfSequence = t->filter.outOfSequenceCount() != outOfSequenceBefore;
  if (outOfSequence) ++cam.counters.outOfSequence;
  const auto camIndex = static_cast<std::size_t>(&cam - cameras_.data());
  int32_t flags = 0;
  switch (outcome) {
    case MeasurementOutcome::kStarted:
      t->lastAcceptedUtime.fill(kNever);
      flags |= lcmt_fused_target::FLAG_NEW_TRACK;
      [[fallthrough]];
    case MeasurementOutcome::kAccepted:
      ++cam.counters.accepted;
      t->lastAcceptedUtime[camIndex] = std::max(t->lastAcceptedUtime[camIndex], exposureUtime);
      break;
    case MeasurementOutcome::kRejected:
      ++cam.counters.rejected;
      return;
    case MeasurementOutcome::kTooLate:
      ++cam.counters.tooLate;
      return;
    case MeasurementOutcome::kInvalid:
      ++cam.counters.invalid;
      return;
  }
  if (outOfSequence) flags |= lcmt_fused_target::FLAG_OUT_OF_SEQUENCE;
  if (assigned) flags |= lcmt_fused_target::FLAG_COVARIANCE_ASSIGNED;
  fillFused(*t, t->filter.state(), masterUtime, flags);
  fused_.measurement_utime = exposureUtime;
  fused_.measurement_camera_id = cam.id;
  t->publishedState = fused_.state;
  fused_.publish_utime = masterUtime;
  fused_.sequence = fusedSequence_++;
  publishFused(config_.fusedChannel, fusedBuffer_);
}

void FusionCore::fillFused(const Target& t, const FilterState& s, int64_t masterUtime,
                           int32_t flags) {
  lcmt_fused_target& f = fused_;
  f.target_id = t.id;
  f.state = wireState(statusOf(s, config_.filter, masterUtime));
  if (f.state == lcmt_fused_target::STATE_COASTING || f.state == lcmt_fused_target::STATE_LOST)
    flags |= lcmt_fused_target::FLAG_COASTING;
  f.flags = flags;
  f.utime = s.timeUtime;
  f.measurement_utime = 0;
  f.measurement_camera_id = -1;
  for (int i = 0; i < 3; ++i) {
    f.position_m[i] = s.positionM[i];
    f.velocity_mps[i] = s.velocityMps[i];
    f.angular_velocity_radps[i] = s.angularVelocityRadps[i];
  }
  Eigen::Quaterniond q = s.orientation.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  f.orientation_wxyz[0] = q.w();
  f.orientation_wxyz[1] = q.x();
  f.orientation_wxyz[2] = q.y();
  f.orientation_wxyz[3] = q.z();
  for (int i = 0; i < 12; ++i) {
    for (int j = 0; j < 12; ++j) f.covariance[i * 12 + j] = s.covariance(i, j);
  }
  // The pose block: dp is state 0..2, dtheta 6..8.
  constexpr int kPoseRows[6] = {0, 1, 2, 6, 7, 8};
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j)
      f.pose_covariance[i * 6 + j] = s.covariance(kPoseRows[i], kPoseRows[j]);
  }
  f.acceleration_noise = config_.filter.accelerationNoise;
  f.angular_acceleration_noise = config_.filter.angularAccelerationNoise;
  f.acquire_measurements = config_.filter.acquireMeasurements;
  f.coast_after_us = config_.filter.coastAfterUs;
  f.lost_after_us = config_.filter.lostAfterUs;
  f.last_accepted_utime = s.lastAcceptedUtime;
  f.accepted_count = s.acceptedCount;
  f.num_cameras = 0;
  std::fill(std::begin(f.camera_ids), std::end(f.camera_ids), 0);
  for (std::size_t k = 0; k < cameras_.size(); ++k) {
    if (t.lastAcceptedUtime[k] != kNever &&
        t.lastAcceptedUtime[k] >= s.lastAcceptedUtime - config_.filter.coastAfterUs) {
      f.camera_ids[f.num_cameras++] = cameras_[k].id;
    }
  }
}

void FusionCore::publishFused(const std::string& channel, std::vector<uint8_t>& buffer) {
  const int maxLen = static_cast<int>(buffer.size());
  // A different length would mean the type gained a variable-size field: refuse, never resize.
  if (fused_.encode(buffer.data(), 0, maxLen) != maxLen ||
      bus_.publish(channel.c_str(), buffer.data(), buffer.size()) < 0) {
    ++publishFailures_;
  }
}

void FusionCore::publishStatus(int64_t masterUtime, int64_t wallUtime) {
  lcmt_fusion_status& m = fusionStatus_;
  m.sequence = statusSequence_++;
  m.utime = masterUtime;
  m.wall_utime = wallUtime;
  m.interval_us = std::max<int64_t>(0, masterUtime - lastStatusUtime_);
  const double intervalS = static_cast<double>(m.interval_us) * 1e-6;
  m.num_cameras = static_cast<int32_t>(cameras_.size());
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    Camera& c = cameras_[i];
    const ClockEstimate& e = c.clock.estimate();
    m.camera_id[i] = c.id;
    m.alive[i] = cameraAlive(static_cast<int>(i), masterUtime) ? 1 : 0;
    m.camera_state[i] = c.edgeState;
    m.since_last_message_us[i] = c.heard ? masterUtime - c.lastMessageUtime : -1;
    m.pose_rate_hz[i] = intervalS > 0 ? static_cast<double>(c.intervalPoses) / intervalS : 0;
    m.clock_valid[i] = e.valid ? 1 : 0;
    m.clock_offset_us[i] = e.offsetUs;
    m.clock_uncertainty_us[i] = std::max(0.0, e.uncertaintyUs);
    m.clock_drift_ppm[i] = e.driftPpm;
    m.clock_steps[i] = c.clock.offsetStepCount();
    m.realtime_steps[i] = c.clock.realtimeStepCount();
    m.latency_count[i] = c.latencyCount;
    m.latency_mean_us[i] = c.latencyCount > 0 ? c.latencySumUs / c.latencyCount : 0;
    m.latency_max_us[i] = c.latencyCount > 0 ? c.latencyMaxUs : 0;
    m.measurements_accepted[i] = c.counters.accepted;
    m.measurements_rejected[i] = c.counters.rejected;
    m.measurements_out_of_sequence[i] = c.counters.outOfSequence;
    m.measurements_too_late[i] = c.counters.tooLate;
    // Poses refused before the filter count as invalid too: the status has no fields of theirs.
    m.measurements_invalid[i] =
        c.counters.invalid + c.counters.implausible + c.counters.sequenceBackwards;
    m.measurements_no_clock[i] = c.counters.noClock;
    c.intervalPoses = 0;
    c.latencyCount = 0;
    c.latencySumUs = 0;
    c.latencyMaxUs = 0;
  }
  int n = 0;
  for (int i = 0; i < targetCount_; ++i) {
    const Target& t = targets_[static_cast<std::size_t>(i)];
    const FilterState& s = t.filter.state();
    const int8_t state = wireState(statusOf(s, config_.filter, masterUtime));
    if (state == 0) continue;  // seen, but no measurement of it ever went in
    m.target_id[n] = t.id;
    m.target_state[n] = state;
    m.since_last_measurement_us[n] = masterUtime - s.lastAcceptedUtime;
    int contributing = 0;
    for (std::size_t k = 0; k < cameras_.size(); ++k) {
      if (t.lastAcceptedUtime[k] != kNever &&
          t.lastAcceptedUtime[k] >= s.lastAcceptedUtime - config_.filter.coastAfterUs)
        ++contributing;
    }
    m.target_num_cameras[n] = contributing;
    ++n;
  }
  m.num_targets = n;
  m.malformed_messages = malformed_ + transportMalformed_;
  m.unknown_camera_messages = unknownCamera_;
  m.target_overflow_messages = targetOverflow_;
  m.publish_failures = publishFailures_;
  lastStatusUtime_ = masterUtime;
  const int maxLen = static_cast<int>(statusBuffer_.size());
  if (m.encode(statusBuffer_.data(), 0, maxLen) != maxLen ||
      bus_.publish(config_.statusChannel.c_str(), statusBuffer_.data(), statusBuffer_.size()) < 0) {
    ++publishFailures_;
  }
}

bool FusionCore::updateAliveness(int64_t masterUtime) {
  bool changed = false;
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    const bool alive = cameraAlive(static_cast<int>(i), masterUtime);
    if (alive != cameras_[i].alive) {
      cameras_[i].alive = alive;
      changed = true;
    }
  }
  return changed;
}

void FusionCore::tick(int64_t masterUtime, int64_t wallUtime) {
  if (!started_) {
    started_ = true;
    lastStatusUtime_ = masterUtime;
    nextStatusUtime_ = masterUtime;
    nextPredictedUtime_ = masterUtime;
  }
  // A camera going dead (or coming back) is news for the master now, not at the next period.
  const bool aliveChanged = updateAliveness(masterUtime);
  for (int i = 0; i < targetCount_; ++i) {
    Target& t = targets_[static_cast<std::size_t>(i)];
    const FilterState& s = t.filter.state();
    const int8_t state = wireState(statusOf(s, config_.filter, masterUtime));
    if (state == 0 || state == t.publishedState) continue;
    fillFused(t, s, masterUtime, lcmt_fused_target::FLAG_STATE_CHANGE);
    fused_.publish_utime = masterUtime;
    fused_.sequence = fusedSequence_++;
    t.publishedState = state;
    publishFused(config_.fusedChannel, fusedBuffer_);
  }
  if (!config_.predictedChannel.empty() && masterUtime >= nextPredictedUtime_) {
    for (int i = 0; i < targetCount_; ++i) {
      const Target& t = targets_[static_cast<std::size_t>(i)];
      const FilterState& s = t.filter.state();
      if (!s.started || statusOf(s, config_.filter, masterUtime) == TrackStatus::kLost) continue;
      fillFused(t, propagateState(s, config_.filter, masterUtime), masterUtime,
                lcmt_fused_target::FLAG_PREDICTED);
      fused_.publish_utime = masterUtime;
      fused_.sequence = predictedSequence_++;
      publishFused(config_.predictedChannel, predictedBuffer_);
    }
    nextPredictedUtime_ += predictedPeriodUs_;
    // Behind by more than a period (a stalled loop): skip, never burst.
    if (nextPredictedUtime_ <= masterUtime) nextPredictedUtime_ = masterUtime + predictedPeriodUs_;
  }
  const bool due = masterUtime >= nextStatusUtime_;
  if (due || aliveChanged) publishStatus(masterUtime, wallUtime);
  if (due) {
    nextStatusUtime_ += statusPeriodUs_;
    if (nextStatusUtime_ <= masterUtime) nextStatusUtime_ = masterUtime + statusPeriodUs_;
  }
}

int64_t FusionCore::nextDeadlineUtime() const {
  if (!started_) return kNever;
  int64_t next = nextStatusUtime_;
  if (!config_.predictedChannel.empty()) next = std::min(next, nextPredictedUtime_);
  for (const Camera& c : cameras_) {
    if (c.alive) next = std::min(next, c.lastMessageUtime + cameraTimeoutUs_ + 1);
  }
  for (int i = 0; i < targetCount_; ++i) {
    const Target& t = targets_[static_cast<std::size_t>(i)];
    const FilterState& s = t.filter.state();
    if (!s.started) continue;
    int64_t change = kFarFuture;
    if (t.publishedState == lcmt_fused_target::STATE_ACQUIRED ||
        t.publishedState == lcmt_fused_target::STATE_TRACKING) {
      change = s.lastAcceptedUtime + config_.filter.coastAfterUs + 1;
    } else if (t.publishedState == lcmt_fused_target::STATE_COASTING) {
      change = s.lastAcceptedUtime + config_.filter.lostAfterUs + 1;
    }
    next = std::min(next, change);
  }
  return next;
}

}  // namespace edgetrack
