// SPDX-License-Identifier: Apache-2.0
// The one interface every frame source (synthetic, V4L2, libcamera, memory) implements.
#pragma once

#include <cstdint>

#include "capture/frame.h"

namespace edgetrack {

struct SourceInfo {
  int width = 0;
  int height = 0;
  PixelFormat format = PixelFormat::kGray8;
  double nominalFps = 0;  ///< frames per second the source aims for; 0 if unknown
};

/// Whether a source's camera is there. Always kStreaming for sources that cannot lose theirs;
/// a SupervisedSource reports its camera's comings and goings.
enum class CameraPresence : uint8_t { kStreaming, kWaitingForCamera, kCameraLost };

struct SourceCounters {
  uint64_t delivered = 0;  ///< frames handed out by dequeue()
  uint64_t dropped = 0;    ///< frames the source skipped or lost (sequence gaps, stale frames)
  uint64_t errored = 0;    ///< frames the source saw but refused (driver error flag, corrupt data)

  // A supervised camera's comings and goings (SupervisedSource); zero for other sources.
  bool supervised = false;  ///< the fields below are meaningful
  CameraPresence presence = CameraPresence::kStreaming;
  uint64_t cameraLosses = 0;     ///< times the camera was lost
  uint64_t cameraReopens = 0;    ///< successful starts after a loss or absence
  int openFailures = 0;          ///< failed starts since the camera last streamed
  int lastErrno = 0;             ///< positive errno of the last loss or failed start; 0 if none
  int64_t nextAttemptUtime = 0;  ///< when the camera is next opened; 0 while it streams
};

/// A camera-like producer of frames. Sources preallocate their buffers in start(); dequeue() and
/// requeue() must not allocate. All calls come from one thread (the frame loop).
///
/// Errors are returned as negative errno values, never thrown:
///  -EAGAIN   no frame within the timeout (not an error)
///  -ENODEV   the device went away; the caller stops and may start() again later
///  -EPIPE    the stream stopped
///  others    as documented by the source
class FrameSource {
 public:
  virtual ~FrameSource() = default;

  /// Allocates buffers and starts streaming. Returns 0 or -errno.
  virtual int start() = 0;
  /// Stops streaming; views not yet requeued become invalid. Safe to call twice.
  virtual void stop() = 0;
  /// Waits at most timeoutMs for the next frame and fills `frame`. Returns 0 or -errno.
  /// The caller must requeue() every frame it got, before it dequeues more than
  /// maxOutstanding() frames.
  virtual int dequeue(FrameView& frame, int timeoutMs) = 0;
  /// Returns a frame's buffer to the source. The view must not be used afterwards.
  virtual void requeue(const FrameView& frame) = 0;

  virtual SourceInfo info() const = 0;
  virtual SourceCounters counters() const = 0;
  /// A short human-readable name ("sim", "v4l2:/dev/video0"), valid for the source's lifetime.
  virtual const char* describe() const = 0;
  /// What the last failure was, where and why, for the log; "" when the source keeps none.
  virtual const char* lastError() const { return ""; }
  /// How many frames the caller may hold at once.
  virtual int maxOutstanding() const { return 1; }
};

/// Holds one dequeued frame and gives it back to its source when it goes out of scope.
class FrameLease {
 public:
  FrameLease() = default;
  FrameLease(FrameSource& source, const FrameView& view) : source_(&source), view_(view) {}
  FrameLease(const FrameLease&) = delete;
  FrameLease& operator=(const FrameLease&) = delete;
  FrameLease(FrameLease&& other) noexcept : source_(other.source_), view_(other.view_) {
    other.source_ = nullptr;
  }
  FrameLease& operator=(FrameLease&& other) noexcept {
    if (this != &other) {
      release();
      source_ = other.source_;
      view_ = other.view_;
      other.source_ = nullptr;
    }
    return *this;
  }
  ~FrameLease() { release(); }

  const FrameView& view() const { return view_; }
  explicit operator bool() const { return source_ != nullptr; }
  void release() {
    if (source_ != nullptr) source_->requeue(view_);
    source_ = nullptr;
  }

 private:
  FrameSource* source_ = nullptr;
  FrameView view_;
};

}  // namespace edgetrack
