// SPDX-License-Identifier: Apache-2.0
// The synthetic camera: renders moving targets into frames with exact ground-truth poses.
#include "sim_source/sim_source.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <new>

#include <fmt/format.h>

#include "common/clock.h"

namespace edgetrack {
namespace {

constexpr int kMaxBuffers = 16;

void sleepUntilUtime(int64_t utime) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(utime / 1000000);
  ts.tv_nsec = static_cast<long>((utime % 1000000) * 1000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

std::string validate(const SimSource::Config& config) {
  if (std::string e = config.camera.validate(); !e.empty()) return "camera: " + e;
  if (config.camera.hasDistortion()) {
    return "camera: lens distortion is not supported by the renderer yet";
  }
  if (config.targets.size() > kMaxTargets) {
    return fmt::format("at most {} targets are supported, got {}", kMaxTargets,
                       config.targets.size());
  }
  std::size_t planar = 0;
  for (std::size_t i = 0; i < config.targets.size(); ++i) {
    const SimSource::Target& t = config.targets[i];
    if (t.trajectory == nullptr) return fmt::format("target {} has no trajectory", t.id);
    switch (t.kind) {
      case SimSource::TargetKind::kCheckerboard:
        if (const char* problem = checkerboardProblem(t.board)) {
          return fmt::format("target {}: {}", t.id, problem);
        }
        ++planar;
        break;
      case SimSource::TargetKind::kAprilTag:
        if (const char* problem = aprilTagProblem(t.tag)) {
          return fmt::format("target {}: {}", t.id, problem);
        }
        if (t.tag.tagId < 0) return fmt::format("target {}: a tag needs a tagId >= 0", t.id);
        ++planar;
        break;
      case SimSource::TargetKind::kTaggedObject:
        if (std::string problem = taggedObjectProblem(t.layout); !problem.empty()) {
          return fmt::format("target {}: layout \"{}\": {}", t.id, t.layout.name, problem);
        }
        planar += taggedObjectTargetCount(t.layout);
        break;
      default:
        return fmt::format("target {}: unknown target kind {}", t.id, static_cast<int>(t.kind));
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (config.targets[j].id == t.id) return fmt::format("target id {} is used twice", t.id);
    }
  }
  if (planar > kMaxSceneTargets) {
    return fmt::format(
        "the targets need {} planar targets (tags, faces, boards); a scene draws "
        "at most {}",
        planar, kMaxSceneTargets);
  }
  if (!std::isfinite(config.fps) || config.fps <= 0 || config.fps > 10000) {
    return fmt::format("fps must be in (0, 10000], got {}", config.fps);
  }
  if (config.format != PixelFormat::kGray8 && config.format != PixelFormat::kRgb8) {
    return fmt::format("format must be GREY or RGB3, got {}", pixelFormatName(config.format));
  }
  if (config.bufferCount < 2 || config.bufferCount > kMaxBuffers) {
    return fmt::format("bufferCount must be 2..{}, got {}", kMaxBuffers, config.bufferCount);
  }
  if (config.render.supersamples < 1 || config.render.supersamples > 8) {
    return fmt::format("supersamples must be 1..8, got {}", config.render.supersamples);
  }
  return {};
}

}  // namespace

std::unique_ptr<SimSource> SimSource::create(Config config, std::string* error) {
  if (std::string problem = validate(config); !problem.empty()) {
    if (error != nullptr) *error = "sim source: " + problem;
    return nullptr;
  }
  return std::unique_ptr<SimSource>(new SimSource(std::move(config)));
}

SimSource::SimSource(Config config) : config_(std::move(config)) {
  scene_.background = config_.background;
  scene_.light = config_.light;
  scene_.material = config_.material;
  scene_.settings = config_.render;
}

SimSource::~SimSource() { stop(); }

int SimSource::start() {
  if (streaming_) return -EBUSY;
  lastError_[0] = '\0';
  if (renderer_ == nullptr) {
    std::string error;
    renderer_ = Renderer::create(config_.camera, &error);
    if (renderer_ == nullptr) {
      std::snprintf(lastError_.data(), lastError_.size(), "sim source: %s", error.c_str());
      return -ENODEV;
    }
  }
  strideBytes_ = config_.camera.width * bytesPerPixel(config_.format);
  const std::size_t bytes = static_cast<std::size_t>(strideBytes_) * config_.camera.height;
  if (slots_.size() != static_cast<std::size_t>(config_.bufferCount)) {
    try {
      slots_.assign(static_cast<std::size_t>(config_.bufferCount), Slot{});
      for (Slot& slot : slots_) slot.pixels.assign(bytes, 0);
    } catch (const std::bad_alloc&) {
      // start() is setup, not the frame path; turn the one allocation failure into an errno.
      slots_.clear();
      std::snprintf(lastError_.data(), lastError_.size(),
                    "sim source: out of memory for %d "
                    "frames of %zu bytes",
                    config_.bufferCount, bytes);
      return -ENOMEM;
    }
  }
  for (Slot& slot : slots_) slot.outstanding = false;
  outstanding_ = 0;
  sequence_ = 0;
  startUtime_ = monotonicUtime();
  firstFrame_ = 0;
  if (config_.monotonicTimeBase) {
    // Sequence n is grid frame firstFrame_ + n, due at its time on the clock itself.
    firstFrame_ =
        static_cast<uint64_t>(std::ceil(static_cast<double>(startUtime_) * config_.fps / 1e6));
    startUtime_ = 0;
  }
  streaming_ = true;
  return 0;
}

void SimSource::stop() {
  streaming_ = false;
  for (Slot& slot : slots_) slot.outstanding = false;
  outstanding_ = 0;
}

int64_t SimSource::dueUtime(uint64_t sequence) const {
  return startUtime_ +
         std::llround(static_cast<double>(firstFrame_ + sequence) * 1e6 / config_.fps);
}

int SimSource::dequeue(FrameView& frame, int timeoutMs) {
  if (!streaming_) return -EPIPE;
  if (config_.frameLimit != 0 && sequence_ >= config_.frameLimit) return -EPIPE;
  if (outstanding_ >= maxOutstanding()) return -EBUSY;

  int64_t exposureUtime = 0;
  if (config_.realtime) {
    int64_t now = monotonicUtime();
    int64_t due = dueUtime(sequence_);
    if (now >= dueUtime(sequence_ + 1)) {
      // The caller fell behind by a whole frame: like a camera, expose the frame whose slot is
      // current and count the skipped ones.
      const auto latest = static_cast<uint64_t>(std::floor(static_cast<double>(now - startUtime_) *
                                                           config_.fps / 1e6)) -
                          firstFrame_;
      if (latest > sequence_) {
        counters_.dropped += latest - sequence_;
        sequence_ = latest;
        due = dueUtime(sequence_);
      }
      if (config_.frameLimit != 0 && sequence_ >= config_.frameLimit) return -EPIPE;
    } else if (due > now) {
      if (timeoutMs >= 0 && due - now > static_cast<int64_t>(timeoutMs) * 1000) {
        sleepUntilUtime(now + static_cast<int64_t>(timeoutMs) * 1000);
        return -EAGAIN;
      }
      sleepUntilUtime(due);
    }
    exposureUtime = due;
  } else {
    exposureUtime = monotonicUtime();
  }

  Slot* slot = nullptr;
  uint32_t slotIndex = 0;
  for (; slotIndex < slots_.size(); ++slotIndex) {
    if (!slots_[slotIndex].outstanding) {
      slot = &slots_[slotIndex];
      break;
    }
  }
  if (slot == nullptr) return -EBUSY;  // unreachable: the ring has one more slot than callers hold

  const double tSeconds = config_.monotonicTimeBase ? static_cast<double>(exposureUtime) * 1e-6
                                                    : static_cast<double>(sequence_) / config_.fps;
  const auto count = static_cast<uint32_t>(config_.targets.size());
  slot->truth.count = count;
  scene_.count = 0;
  int rc = 0;
  for (uint32_t i = 0; i < count && rc == 0; ++i) {
    const Target& t = config_.targets[i];
    const Pose pose = t.trajectory->at(tSeconds);
    slot->truth.targets[i].targetId = t.id;
    slot->truth.targets[i].pose = pose;
    if (t.hiddenToS > t.hiddenFromS) {
      const double tIn = t.hiddenPeriodS > 0 ? std::fmod(tSeconds, t.hiddenPeriodS) : tSeconds;
      if (tIn >= t.hiddenFromS && tIn < t.hiddenToS) continue;
    }
    if (t.kind == TargetKind::kTaggedObject) {
      rc = appendTaggedObject(scene_, t.id, t.layout, pose);
      continue;
    }
    // create() checked that every target fits the scene.
    SceneTarget& s = scene_.targets[scene_.count++];
    s = SceneTarget{};
    s.id = t.id;
    s.pose = pose;
    if (t.kind == TargetKind::kAprilTag) {
      s.kind = PatternKind::kAprilTag;
      s.tag = t.tag;
    } else {
      s.kind = PatternKind::kCheckerboard;
      s.board = t.board;
    }
  }
  const bool placed = rc == 0;
  if (placed) rc = renderer_->render(scene_, config_.format, slot->pixels.data(), strideBytes_);
  if (rc != 0) {
    ++counters_.errored;
    std::snprintf(lastError_.data(), lastError_.size(), "sim source: frame %llu: %s",
                  static_cast<unsigned long long>(sequence_),
                  placed ? renderer_->lastError() : "a tagged object does not fit the scene");
    ++sequence_;
    return -EIO;
  }

  slot->sequence = sequence_;
  slot->outstanding = true;
  ++outstanding_;
  frame = FrameView{};
  frame.data = slot->pixels.data();
  frame.sizeBytes = slot->pixels.size();
  frame.width = config_.camera.width;
  frame.height = config_.camera.height;
  frame.strideBytes = strideBytes_;
  frame.format = config_.format;
  frame.sequence = sequence_;
  frame.exposureUtime = exposureUtime;
  frame.availableUtime = monotonicUtime();
  frame.slot = slotIndex;
  frame.truth = &slot->truth;
  ++sequence_;
  ++counters_.delivered;
  return 0;
}

void SimSource::requeue(const FrameView& frame) {
  if (frame.slot >= slots_.size()) return;
  Slot& slot = slots_[frame.slot];
  // A view from before a stop() or of a slot already returned must not free a newer frame.
  if (!slot.outstanding || slot.sequence != frame.sequence) return;
  slot.outstanding = false;
  --outstanding_;
}

SourceInfo SimSource::info() const {
  SourceInfo i;
  i.width = config_.camera.width;
  i.height = config_.camera.height;
  i.format = config_.format;
  i.nominalFps = config_.fps;
  return i;
}

}  // namespace edgetrack
