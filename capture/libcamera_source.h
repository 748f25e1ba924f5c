// SPDX-License-Identifier: Apache-2.0
// The libcamera camera source: one camera's stream, with requests allocated once and recycled.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "capture/frame_source.h"

namespace libcamera {
class Camera;
class CameraManager;
class FrameBufferAllocator;
class Request;
class Stream;
}  // namespace libcamera

namespace edgetrack {

struct LibcameraSourceConfig {
  std::string cameraId;  ///< libcamera's id; empty: the first camera
  int width = 640;       ///< pixels
  int height = 480;
  /// kGray8 streams libcamera's R8; kYuyv streams YUYV. `nv12Luma` streams NV12 and hands out
  /// its Y plane as gray (what most CSI pipelines offer).
  PixelFormat format = PixelFormat::kGray8;
  bool nv12Luma = false;
  int bufferCount = 4;
};

/// Streams from a libcamera camera. start() starts a CameraManager, selects the camera, configures
/// one stream, allocates its buffers, maps them and creates one request per buffer; dequeue() and
/// requeue() only move those requests between libcamera and the frame loop.
///
/// It cannot be fed frames on the build machines (no camera libcamera supports there); its error
/// paths are tested: with no camera, start() returns -ENODEV and lastError() says so.
class LibcameraSource final : public FrameSource {
 public:
  static std::unique_ptr<LibcameraSource> create(LibcameraSourceConfig config, std::string* error);
  ~LibcameraSource() override;

  /// Returns 0; -ENODEV when there is no such camera (or none at all); -EBUSY when another
  /// process holds it; -EINVAL when it cannot stream the configured format and size. Every
  /// failure leaves lastError() saying what and why, and everything closed.
  int start() override;
  /// Stops the camera (libcamera completes or cancels the requests in flight), then frees the
  /// requests, the buffers and the manager. Safe to call twice.
  void stop() override;
  int dequeue(FrameView& frame, int timeoutMs) override;
  void requeue(const FrameView& frame) override;

  SourceInfo info() const override;
  SourceCounters counters() const override;
  const char* describe() const override { return describe_.c_str(); }
  int maxOutstanding() const override;
  const char* lastError() const override { return lastError_.c_str(); }

 private:
  struct Slot {
    std::unique_ptr<libcamera::Request> request;
    const uint8_t* data = nullptr;  ///< plane 0, mapped once
    std::size_t length = 0;
    void* map = nullptr;
    std::size_t mapLength = 0;
  };

  explicit LibcameraSource(LibcameraSourceConfig config);
  int fail(int rc, const std::string& what);
  void onRequestCompleted(libcamera::Request* request);  // libcamera's thread

  LibcameraSourceConfig config_;
  std::string describe_;
  std::string lastError_;
  std::unique_ptr<libcamera::CameraManager> manager_;
  std::shared_ptr<libcamera::Camera> camera_;
  bool acquired_ = false;
  bool running_ = false;
  std::unique_ptr<libcamera::FrameBufferAllocator> allocator_;
  libcamera::Stream* stream_ = nullptr;
  std::vector<Slot> slots_;
  int width_ = 0, height_ = 0, stride_ = 0;

  // Completed requests, filled by libcamera's thread and drained by the frame loop: a fixed ring
  // of slot indices (no allocation), guarded by mutex_.
  std::mutex mutex_;
  std::condition_variable ready_;
  std::vector<uint32_t> completed_;
  std::size_t head_ = 0, count_ = 0;
  bool lost_ = false;
  int outstanding_ = 0;
  uint64_t sequenceBase_ = 0, lastSequence_ = 0;
  bool haveSequence_ = false;
  SourceCounters counters_;
};

/// Camera ids libcamera sees, or an empty list and *error on failure. Starts (and stops) its own
/// CameraManager: not while a LibcameraSource is running (libcamera allows one per process).
std::vector<std::string> listLibcameraCameras(std::string* error);

}  // namespace edgetrack
