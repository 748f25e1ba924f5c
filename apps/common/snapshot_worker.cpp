// SPDX-License-Identifier: Apache-2.0
// The daemon's low-rate annotated snapshot, copied on the frame loop, encoded on a worker.
#include "apps/common/snapshot_worker.h"

#include <turbojpeg.h>

#include <algorithm>
#include <cmath>

#include <spdlog/spdlog.h>
#include <opencv2/imgproc.hpp>

#include "common/clock.h"

namespace edgetrack {

std::unique_ptr<SnapshotWorker> SnapshotWorker::create(const SnapshotConfig& config,
                                                       const CameraModel& camera,
                                                       std::vector<AnnotationTarget> targets,
                                                       int32_t cameraId, int64_t clockOffsetUs,
                                                       MessageBus& bus, std::string* error) {
  std::unique_ptr<SnapshotWorker> w(new SnapshotWorker(config, camera, std::move(targets), bus));
  w->jpegEncoder_ = tjInitCompress();
  if (w->jpegEncoder_ == nullptr) {
    *error = fmt::format("snapshot: libturbojpeg: {}", tjGetErrorStr2(nullptr));
    return nullptr;
  }
  w->message_.camera_id = cameraId;
  w->clockOffsetUs_ = clockOffsetUs;
  w->thread_ = std::thread([p = w.get()] { p->run(); });
  return w;
}

SnapshotWorker::SnapshotWorker(const SnapshotConfig& config, const CameraModel& camera,
                               std::vector<AnnotationTarget> targets, MessageBus& bus)
    : config_(config), camera_(camera), targets_(std::move(targets)), bus_(bus) {
  width_ = std::min(config_.maxWidth, camera_.width);
  height_ = std::max(1, static_cast<int>(std::lround(static_cast<double>(camera_.height) * width_ /
                                                     camera_.width)));
  periodUs_ = static_cast<int64_t>(config_.periodS * 1e6);
  // Nearest-neighbour sampling at each snapshot pixel's centre.
  sourceX_.resize(static_cast<std::size_t>(width_));
  sourceY_.resize(static_cast<std::size_t>(height_));
  for (int x = 0; x < width_; ++x) {
    sourceX_[static_cast<std::size_t>(x)] =
        std::min(camera_.width - 1, static_cast<int>((x + 0.5) * camera_.width / width_));
  }
  for (int y = 0; y < height_; ++y) {
    sourceY_[static_cast<std::size_t>(y)] =
        std::min(camera_.height - 1, static_cast<int>((y + 0.5) * camera_.height / height_));
  }
  gray_.create(height_, width_, CV_8UC1);
  bgr_.create(height_, width_, CV_8UC3);
  message_.width = width_;
  message_.height = height_;
  const unsigned long maxJpeg = tjBufSize(width_, height_, TJSAMP_420);
  message_.jpeg.resize(maxJpeg);
  message_.jpeg_size = static_cast<int32_t>(maxJpeg);
  encoded_.resize(static_cast<std::size_t>(message_.getEncodedSize()));
}

SnapshotWorker::~SnapshotWorker() {
  if (thread_.joinable()) {
    stop_.store(true);
    wake_.release();
    thread_.join();
  }
  if (jpegEncoder_ != nullptr) tjDestroy(jpegEncoder_);
}

void SnapshotWorker::onFrame(const FrameView& frame, const TrackResult& result) {
  const int64_t now = monotonicUtime();
  if (now < nextDueUtime_) return;
  // The next period starts now: a late frame does not make the next snapshot come sooner.
  nextDueUtime_ = now + periodUs_;
  if (busy_.load(std::memory_order_acquire)) {
    skippedBusy_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const int bytesPerPixel = frame.format == PixelFormat::kGray8  ? 1
                            : frame.format == PixelFormat::kYuyv ? 2
                            : frame.format == PixelFormat::kRgb8 ? 3
                                                                 : 0;
  if (bytesPerPixel == 0 || frame.width != camera_.width || frame.height != camera_.height ||
      frame.data == nullptr || frame.strideBytes < frame.width * bytesPerPixel ||
      frame.sizeBytes < static_cast<std::size_t>(frame.strideBytes) * (frame.height - 1) +
                            static_cast<std::size_t>(frame.width * bytesPerPixel)) {
    skippedFormat_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  for (int y = 0; y < height_; ++y) {
    const uint8_t* row = frame.data + static_cast<std::size_t>(sourceY_[y]) * frame.strideBytes;
    uint8_t* out = gray_.ptr<uint8_t>(y);
    for (int x = 0; x < width_; ++x) {
      const uint8_t* p = row + static_cast<std::size_t>(sourceX_[x]) * bytesPerPixel;
      // Luma: YUYV's Y is the pixel's first byte; RGB by BT.601's weights.
      out[x] = bytesPerPixel == 3 ? static_cast<uint8_t>((77 * p[0] + 150 * p[1] + 29 * p[2]) >> 8)
                                  : p[0];
    }
  }
  result_ = result;
  exposureUtime_ = frame.exposureUtime;
  sequence_ = frame.sequence;
  busy_.store(true, std::memory_order_release);
  wake_.release();
}

void SnapshotWorker::run() {
  for (;;) {
    wake_.acquire();
    if (stop_.load()) return;
    if (!busy_.load(std::memory_order_acquire)) continue;
    encodeAndPublish();
    busy_.store(false, std::memory_order_release);
  }
}

void SnapshotWorker::encodeAndPublish() {
  cv::cvtColor(gray_, bgr_, cv::COLOR_GRAY2BGR);
  annotateImage(bgr_, static_cast<double>(width_) / camera_.width, camera_, result_, targets_);
  unsigned char* jpeg = message_.jpeg.data();
  unsigned long jpegSize = message_.jpeg.size();
  if (tjCompress2(jpegEncoder_, bgr_.data, width_, static_cast<int>(bgr_.step[0]), height_,
                  TJPF_BGR, &jpeg, &jpegSize, TJSAMP_420, config_.jpegQuality,
                  TJFLAG_NOREALLOC) != 0 ||
      jpeg != message_.jpeg.data() || jpegSize > message_.jpeg.size()) {
    if (failures_.fetch_add(1) == 0) {
      spdlog::warn("snapshot: JPEG encoding failed: {}", tjGetErrorStr2(jpegEncoder_));
    }
    return;
  }
  // lcm-gen's encoder writes jpeg_size bytes of jpeg: the vector keeps its size, nothing
  // allocates.
  message_.jpeg_size = static_cast<int32_t>(jpegSize);
  message_.utime = exposureUtime_ + clockOffsetUs_;
  message_.sequence = static_cast<int64_t>(sequence_);
  const int size = message_.getEncodedSize();
  if (message_.encode(encoded_.data(), 0, size) != size) {
    failures_.fetch_add(1);
    return;
  }
  const int rc =
      bus_.publish(config_.channel.c_str(), encoded_.data(), static_cast<std::size_t>(size));
  if (rc < 0) {
    if (failures_.fetch_add(1) == 0) spdlog::warn("snapshot: publish failed: {}", rc);
    return;
  }
  published_.fetch_add(1);
}

SnapshotCounters SnapshotWorker::counters() const {
  SnapshotCounters c;
  c.published = published_.load();
  c.skippedBusy = skippedBusy_.load();
  c.skippedFormat = skippedFormat_.load();
  c.failures = failures_.load();
  return c;
}

}  // namespace edgetrack
