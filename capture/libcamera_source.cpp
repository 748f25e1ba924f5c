// SPDX-License-Identifier: Apache-2.0
// The libcamera camera source: one camera's stream, with requests allocated once and recycled.
#include "capture/libcamera_source.h"

#include <sys/mman.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/formats.h>
#include <libcamera/framebuffer.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/request.h>
#include <libcamera/stream.h>

#include "common/clock.h"

namespace edgetrack {

std::unique_ptr<LibcameraSource> LibcameraSource::create(LibcameraSourceConfig config,
                                                         std::string* error) {
  const auto bad = [&](const std::string& why) -> std::unique_ptr<LibcameraSource> {
    if (error) *error = "libcamera source: " + why;
    return nullptr;
  };
  if (config.width <= 0 || config.height <= 0) return bad("width and height must be > 0");
  if (config.nv12Luma) config.format = PixelFormat::kGray8;
  if (config.format != PixelFormat::kGray8 && config.format != PixelFormat::kYuyv) {
    return bad(std::string("pixel format ") + pixelFormatName(config.format) +
               " is not supported (GREY, YUYV or NV12)");
  }
  if (config.bufferCount < 2 || config.bufferCount > 32) return bad("buffers must be 2..32");
  return std::unique_ptr<LibcameraSource>(new LibcameraSource(std::move(config)));
}

LibcameraSource::LibcameraSource(LibcameraSourceConfig config)
    : config_(std::move(config)),
      describe_("libcamera:" +
                (config_.cameraId.empty() ? std::string("first") : config_.cameraId)) {
  width_ = config_.width;
  height_ = config_.height;
}

LibcameraSource::~LibcameraSource() { stop(); }

int LibcameraSource::fail(int rc, const std::string& what) {
  lastError_ = describe_ + ": " + what;
  stop();
  return rc;
}

int LibcameraSource::start() {
  stop();
  lastError_.clear();
  manager_ = std::make_unique<libcamera::CameraManager>();
  if (const int rc = manager_->start(); rc < 0) {
    return fail(rc, std::string("cannot start the camera manager: ") + std::strerror(-rc));
  }
  const auto cameras = manager_->cameras();
  if (cameras.empty()) {
    return fail(-ENODEV,
                "libcamera finds no camera (is one connected, and is its pipeline "
                "handler built into this libcamera?)");
  }
  if (config_.cameraId.empty()) {
    camera_ = cameras.front();
  } else {
    camera_ = manager_->get(config_.cameraId);
    if (!camera_) {
      std::string ids;
      for (const auto& c : cameras) ids += "\n  " + c->id();
      return fail(-ENODEV, "no camera with this id; libcamera has:" + ids);
    }
  }
  describe_ = "libcamera:" + camera_->id();
  if (const int rc = camera_->acquire(); rc < 0) {
    return fail(rc, std::string("cannot acquire (another process has it?): ") + std::strerror(-rc));
  }
  acquired_ = true;
  std::unique_ptr<libcamera::CameraConfiguration> cc =
      camera_->generateConfiguration({libcamera::StreamRole::Viewfinder});
  if (!cc || cc->size() != 1) return fail(-EINVAL, "cannot generate a stream configuration");
  libcamera::StreamConfiguration& sc = cc->at(0);
  const libcamera::PixelFormat want = config_.nv12Luma ? libcamera::formats::NV12
                                      : config_.format == PixelFormat::kYuyv
                                          ? libcamera::formats::YUYV
                                          : libcamera::formats::R8;
  sc.pixelFormat = want;
  sc.size =
      libcamera::Size(static_cast<unsigned>(config_.width), static_cast<unsigned>(config_.height));
  sc.bufferCount = static_cast<unsigned>(config_.bufferCount);
  if (cc->validate() == libcamera::CameraConfiguration::Invalid) {
    return fail(-EINVAL,
                "the camera cannot stream " + want.toString() + " at " + sc.size.toString());
  }
  if (sc.pixelFormat != want) {
    return fail(-EINVAL,
                "the camera offers " + sc.pixelFormat.toString() + ", not " + want.toString());
  }
  if (const int rc = camera_->configure(cc.get()); rc < 0) {
    return fail(rc, std::string("configure: ") + std::strerror(-rc));
  }
  width_ = static_cast<int>(sc.size.width);
  height_ = static_cast<int>(sc.size.height);
  stride_ = static_cast<int>(sc.stride);
  stream_ = sc.stream();

  allocator_ = std::make_unique<libcamera::FrameBufferAllocator>(camera_);
  if (allocator_->allocate(stream_) < 0) return fail(-ENOMEM, "cannot allocate buffers");
  const auto& buffers = allocator_->buffers(stream_);
  slots_.resize(buffers.size());
  completed_.assign(buffers.size(), 0);
  head_ = count_ = 0;
  for (std::size_t i = 0; i < buffers.size(); ++i) {
    libcamera::FrameBuffer* fb = buffers[i].get();
    const libcamera::FrameBuffer::Plane& plane = fb->planes()[0];
    Slot& s = slots_[i];
    s.mapLength = plane.offset + plane.length;
    s.map = mmap(nullptr, s.mapLength, PROT_READ, MAP_SHARED, plane.fd.get(), 0);
    if (s.map == MAP_FAILED) {
      s.map = nullptr;
      return fail(-errno, "cannot map a buffer");
    }
    s.data = static_cast<const uint8_t*>(s.map) + plane.offset;
    s.length = plane.length;
    s.request = camera_->createRequest(i);
    if (!s.request || s.request->addBuffer(stream_, fb) < 0) {
      return fail(-ENOMEM, "cannot create a request");
    }
  }
  camera_->requestCompleted.connect(this, &LibcameraSource::onRequestCompleted);
  if (const int rc = camera_->start(); rc < 0) {
    return fail(rc, std::string("cannot start streaming: ") + std::strerror(-rc));
  }
  running_ = true;
  for (Slot& s : slots_) {
    if (const int rc = camera_->queueRequest(s.request.get()); rc < 0) {
      return fail(rc, std::string("cannot queue a request: ") + std::strerror(-rc));
    }
  }
  haveSequence_ = false;
  return 0;
}

void LibcameraSource::onRequestCompleted(libcamera::Request* request) {
  std::lock_guard<std::mutex> lock(mutex_);
  // Cancelled requests come back when stop() runs; they hold no frame.
  if (request->status() == libcamera::Request::RequestCancelled) return;
  if (count_ < completed_.size()) {
    completed_[(head_ + count_) % completed_.size()] = static_cast<uint32_t>(request->cookie());
    ++count_;
  }
  ready_.notify_one();
}

int LibcameraSource::dequeue(FrameView& frame, int timeoutMs) {
  if (!running_) return lost_ ? -ENODEV : -EPIPE;
  if (outstanding_ >= maxOutstanding()) return -EBUSY;
  for (;;) {
    uint32_t index;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      if (!ready_.wait_for(lock, std::chrono::milliseconds(timeoutMs), [&] { return count_ > 0; }))
        return -EAGAIN;
      index = completed_[head_];
      head_ = (head_ + 1) % completed_.size();
      --count_;
    }
    Slot& s = slots_[index];
    libcamera::FrameBuffer* fb = s.request->buffers().begin()->second;
    const libcamera::FrameMetadata& md = fb->metadata();
    const uint64_t seq = md.sequence;
    if (haveSequence_ && seq > lastSequence_ + 1) counters_.dropped += seq - lastSequence_ - 1;
    haveSequence_ = true;
    lastSequence_ = seq;
    if (md.status != libcamera::FrameMetadata::FrameSuccess) {
      ++counters_.errored;
      s.request->reuse(libcamera::Request::ReuseBuffers);
      camera_->queueRequest(s.request.get());
      continue;
    }
    frame = FrameView{};
    frame.data = s.data;
    frame.sizeBytes = s.length;
    frame.width = width_;
    frame.height = height_;
    frame.strideBytes = stride_;
    frame.format = config_.format;
    frame.sequence = sequenceBase_ + seq;
    // libcamera passes on the V4L2 buffer time: nanoseconds of CLOCK_MONOTONIC.
    frame.exposureUtime = static_cast<int64_t>(md.timestamp / 1000);
    frame.availableUtime = monotonicUtime();
    frame.slot = index;
    ++outstanding_;
    ++counters_.delivered;
    return 0;
  }
}

void LibcameraSource::requeue(const FrameView& frame) {
  if (outstanding_ > 0) --outstanding_;
  if (!running_ || frame.slot >= slots_.size()) return;
  Slot& s = slots_[frame.slot];
  s.request->reuse(libcamera::Request::ReuseBuffers);
  if (camera_->queueRequest(s.request.get()) == -ENODEV) lost_ = true;
}

void LibcameraSource::stop() {
  if (running_) {
    camera_->stop();  // waits for libcamera to complete or cancel every request in flight
    running_ = false;
    sequenceBase_ += lastSequence_ + 1;
  }
  if (camera_) camera_->requestCompleted.disconnect(this);
  for (Slot& s : slots_) {
    if (s.map != nullptr) munmap(s.map, s.mapLength);
    s.request.reset();
  }
  slots_.clear();
  if (allocator_ && stream_) allocator_->free(stream_);
  allocator_.reset();
  stream_ = nullptr;
  if (acquired_) camera_->release();
  acquired_ = false;
  camera_.reset();
  if (manager_) manager_->stop();
  manager_.reset();
  std::lock_guard<std::mutex> lock(mutex_);
  head_ = count_ = 0;
  outstanding_ = 0;
}

SourceInfo LibcameraSource::info() const { return SourceInfo{width_, height_, config_.format, 0}; }

SourceCounters LibcameraSource::counters() const { return counters_; }

int LibcameraSource::maxOutstanding() const {
  const int n = slots_.empty() ? config_.bufferCount : static_cast<int>(slots_.size());
  return std::max(1, n - 2);
}

std::vector<std::string> listLibcameraCameras(std::string* error) {
  std::vector<std::string> ids;
  libcamera::CameraManager manager;
  if (const int rc = manager.start(); rc < 0) {
    if (error)
      *error = std::string("libcamera: cannot start the camera manager: ") + std::strerror(-rc);
    return ids;
  }
  for (const auto& c : manager.cameras()) ids.push_back(c->id());
  manager.stop();
  return ids;
}

}  // namespace edgetrack
