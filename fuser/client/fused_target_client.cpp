// SPDX-License-Identifier: Apache-2.0
// The master's side of edgetrack-fuser: the latest fused state of each target, predicted to any
// time from a control loop, without locks or allocation.
#include "fuser/client/fused_target_client.h"

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <thread>

#include "edgetrack/lcmt_fused_target.hpp"
#include "fusion/pose_filter.h"
#include "transport/decode.h"
#include "transport/message_source.h"

namespace edgetrack {
namespace {

// What predictFromState needs of one message, as plain numbers.
struct Payload {
  int64_t timeUtime;
  int64_t lastAcceptedUtime;
  int64_t acceptedCount;
  int64_t acquireMeasurements;
  int64_t coastAfterUs;
  int64_t lostAfterUs;
  double accelerationNoise;
  double angularAccelerationNoise;
  double position[3];
  double velocity[3];
  double orientation[4];
  double angularVelocity[3];
  double covariance[144];
};
static_assert(sizeof(Payload) % sizeof(uint64_t) == 0);
static_assert(FusedPrediction::kAcquired == lcmt_fused_target::STATE_ACQUIRED);
static_assert(FusedPrediction::kTracking == lcmt_fused_target::STATE_TRACKING);
static_assert(FusedPrediction::kCoasting == lcmt_fused_target::STATE_COASTING);
static_assert(FusedPrediction::kLost == lcmt_fused_target::STATE_LOST);
constexpr std::size_t kWords = sizeof(Payload) / sizeof(uint64_t);

// One target: a sequence lock over the payload's words. The words are atomics accessed relaxed,
// so a reader racing the writer reads torn values (and retries) but never has a data race.
struct Slot {
  std::atomic<int32_t> id{-1};
  std::atomic<uint32_t> sequence{0};  // odd while the writer writes
  std::array<std::atomic<uint64_t>, kWords> words{};
  int64_t storedUtime = 0;  // the writer's own: the stored state's time
};

}  // namespace

struct FusedTargetClient::Impl {
  std::array<Slot, kMaxTargets> slots;
  std::atomic<int> count{0};  // slots in use, each published before count covers it
  std::atomic<int64_t> stored{0};
  std::atomic<int64_t> refused{0};
  lcmt_fused_target message{};
  Payload scratch{};
  std::unique_ptr<MessageSource> bus;
  std::thread thread;
  std::atomic<bool> stopping{false};

  void write(Slot& slot, const Payload& p) {
    uint64_t w[kWords];
    std::memcpy(w, &p, sizeof(p));
    const uint32_t s = slot.sequence.load(std::memory_order_relaxed);
    slot.sequence.store(s + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    for (std::size_t i = 0; i < kWords; ++i) slot.words[i].store(w[i], std::memory_order_relaxed);
    slot.sequence.store(s + 2, std::memory_order_release);
  }

  static void read(const Slot& slot, Payload* p) {
    uint64_t w[kWords];
    for (;;) {
      const uint32_t before = slot.sequence.load(std::memory_order_acquire);
      if (before & 1u) continue;
      for (std::size_t i = 0; i < kWords; ++i) w[i] = slot.words[i].load(std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_acquire);
      if (slot.sequence.load(std::memory_order_relaxed) == before) break;
    }
    std::memcpy(p, w, sizeof(*p));
  }

  const Slot* find(int32_t id) const {
    const int n = count.load(std::memory_order_acquire);
    for (int i = 0; i < n; ++i) {
      const Slot& s = slots[static_cast<std::size_t>(i)];
      if (s.id.load(std::memory_order_relaxed) == id) return &s;
    }
    return nullptr;
  }
};

FusedTargetClient::FusedTargetClient() : impl_(std::make_unique<Impl>()) {}

FusedTargetClient::~FusedTargetClient() { stop(); }

int FusedTargetClient::handleMessage(const uint8_t* data, std::size_t size) {
  Impl& d = *impl_;
  lcmt_fused_target& m = d.message;
  int rc = decode(data, size, &m);
  if (rc == 0 && (m.flags & lcmt_fused_target::FLAG_PREDICTED) != 0) rc = -EINVAL;
  Slot* slot = nullptr;
  if (rc == 0) {
    slot = const_cast<Slot*>(d.find(m.target_id));
    if (slot == nullptr) {
      const int n = d.count.load(std::memory_order_relaxed);
      if (n == kMaxTargets) {
        rc = -ENOSPC;
      } else {
        slot = &d.slots[static_cast<std::size_t>(n)];
        slot->id.store(m.target_id, std::memory_order_relaxed);
        slot->storedUtime = INT64_MIN;
      }
    }
  }
  if (rc < 0) {
    d.refused.fetch_add(1, std::memory_order_relaxed);
    return rc;
  }
  // A state older than the one held (messages reordered on the way) is not worth going back to;
  // a lifecycle change of the same state is stored (its lifecycle fields are the same anyway).
  if (m.utime < slot->storedUtime) return 0;
  Payload& p = d.scratch;
  p.timeUtime = m.utime;
  p.lastAcceptedUtime = m.last_accepted_utime;
  p.acceptedCount = m.accepted_count;
  p.acquireMeasurements = m.acquire_measurements;
  p.coastAfterUs = m.coast_after_us;
  p.lostAfterUs = m.lost_after_us;
  p.accelerationNoise = m.acceleration_noise;
  p.angularAccelerationNoise = m.angular_acceleration_noise;
  std::memcpy(p.position, m.position_m, sizeof(p.position));
  std::memcpy(p.velocity, m.velocity_mps, sizeof(p.velocity));
  std::memcpy(p.orientation, m.orientation_wxyz, sizeof(p.orientation));
  std::memcpy(p.angularVelocity, m.angular_velocity_radps, sizeof(p.angularVelocity));
  std::memcpy(p.covariance, m.covariance, sizeof(p.covariance));
  d.write(*slot, p);
  slot->storedUtime = m.utime;
  // A new slot becomes visible to readers only now, with its first state in place.
  const int n = d.count.load(std::memory_order_relaxed);
  if (slot == &d.slots[static_cast<std::size_t>(n)])
    d.count.store(n + 1, std::memory_order_release);
  d.stored.fetch_add(1, std::memory_order_relaxed);
  return 0;
}

bool FusedTargetClient::predict(int32_t targetId, int64_t masterUtime, FusedPrediction* out) const {
  const Slot* slot = impl_->find(targetId);
  if (slot == nullptr || out == nullptr) return false;
  Payload p;
  Impl::read(*slot, &p);
  FilterState s;
  s.started = true;
  s.timeUtime = p.timeUtime;
  s.positionM = Eigen::Vector3d(p.position[0], p.position[1], p.position[2]);
  s.velocityMps = Eigen::Vector3d(p.velocity[0], p.velocity[1], p.velocity[2]);
  s.orientation =
      Eigen::Quaterniond(p.orientation[0], p.orientation[1], p.orientation[2], p.orientation[3]);
  s.angularVelocityRadps =
      Eigen::Vector3d(p.angularVelocity[0], p.angularVelocity[1], p.angularVelocity[2]);
  for (int i = 0; i < 12; ++i) {
    for (int j = 0; j < 12; ++j) s.covariance(i, j) = p.covariance[i * 12 + j];
  }
  s.lastAcceptedUtime = p.lastAcceptedUtime;
  s.acceptedCount = static_cast<int>(p.acceptedCount);
  PoseFilterOptions o;
  o.accelerationNoise = p.accelerationNoise;
  o.angularAccelerationNoise = p.angularAccelerationNoise;
  o.acquireMeasurements = static_cast<int>(p.acquireMeasurements);
  o.coastAfterUs = p.coastAfterUs;
  o.lostAfterUs = p.lostAfterUs;
  const PosePrediction r = predictFromState(s, o, masterUtime);

  out->targetId = targetId;
  switch (r.status) {
    case TrackStatus::kAcquired:
      out->state = lcmt_fused_target::STATE_ACQUIRED;
      break;
    case TrackStatus::kTracking:
      out->state = lcmt_fused_target::STATE_TRACKING;
      break;
    case TrackStatus::kCoasting:
      out->state = lcmt_fused_target::STATE_COASTING;
      break;
    default:
      out->state = lcmt_fused_target::STATE_LOST;
      break;
  }
  out->utime = masterUtime;
  out->stateUtime = p.timeUtime;
  out->lastAcceptedUtime = p.lastAcceptedUtime;
  out->acceptedCount = static_cast<int32_t>(p.acceptedCount);
  Eigen::Quaterniond q = r.pose.orientation;
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  for (int i = 0; i < 3; ++i) {
    out->positionM[i] = r.pose.positionM[i];
    out->velocityMps[i] = r.velocityMps[i];
    out->angularVelocityRadps[i] = r.angularVelocityRadps[i];
  }
  out->orientationWxyz[0] = q.w();
  out->orientationWxyz[1] = q.x();
  out->orientationWxyz[2] = q.y();
  out->orientationWxyz[3] = q.z();
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) out->covariance[i * 6 + j] = r.covariance(i, j);
  }
  return true;
}

int FusedTargetClient::start(const std::string& url, const std::string& channel,
                             std::string* error) {
  Impl& d = *impl_;
  if (d.thread.joinable()) {
    if (error) *error = "already started";
    return -EALREADY;
  }
  // udpm:// goes through our own checked receiver, not liblcm's (see openMessageSource).
  d.bus = openMessageSource(url, error);
  if (!d.bus) return -EIO;
  // LCM subscribes by regular expression: the channel's name literally.
  std::string regex;
  for (const char c : channel.empty() ? std::string("EDGETRACK_FUSED") : channel) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '_' || c == '-';
    if (!plain) regex += '\\';
    regex += c;
  }
  const int rc =
      d.bus->subscribeRaw(regex, [this](const char*, const uint8_t* data, std::size_t size,
                                        int64_t) { handleMessage(data, size); });
  if (rc < 0) {
    if (error) *error = "cannot subscribe to " + channel;
    d.bus.reset();
    return rc;
  }
  d.stopping.store(false);
  d.thread = std::thread([&d] {
    while (!d.stopping.load(std::memory_order_relaxed)) d.bus->handleTimeout(50);
  });
  return 0;
}

void FusedTargetClient::stop() {
  Impl& d = *impl_;
  if (!d.thread.joinable()) return;
  d.stopping.store(true);
  d.thread.join();
  d.bus.reset();
}

int64_t FusedTargetClient::messagesStored() const {
  return impl_->stored.load(std::memory_order_relaxed);
}

int64_t FusedTargetClient::messagesRefused() const {
  return impl_->refused.load(std::memory_order_relaxed);
}

}  // namespace edgetrack
