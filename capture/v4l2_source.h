// SPDX-License-Identifier: Apache-2.0
// The V4L2 camera source: mmap streaming from one video capture node into FrameViews.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "capture/frame_source.h"
#include "capture/mjpeg_decoder.h"
#include "capture/v4l2_device.h"

struct v4l2_buffer;  // <linux/videodev2.h>

namespace edgetrack {

struct V4l2NamedControl {
  std::string name;  ///< the driver's name or its v4l2-ctl key ("brightness", "Focus, Absolute")
  int64_t value = 0;
};

struct V4l2SourceConfig {
  std::string device;  ///< a path, a /dev/v4l/by-id name, or a card name / bus info
  int width = 640;     ///< pixels, requested; info() has what the driver gave
  int height = 480;
  double fps = 30.0;  ///< requested frames per second; 0 leaves the driver's rate
  PixelFormat format = PixelFormat::kGray8;  ///< kGray8 (GREY), kYuyv (YUYV) or kMjpeg (MJPG)
  int bufferCount = 4;                       ///< mmap ring size asked of the driver (2..32)
  int input = -1;           ///< VIDIOC_S_INPUT before anything else; -1 leaves the current one
  int64_t exposureUs = -1;  ///< >= 0: auto exposure off, exposure_time_absolute = this
  int64_t gain = -1;        ///< >= 0: auto gain off (where there is one), gain = this
  std::vector<V4l2NamedControl> controls;  ///< applied in order, after exposure and gain
  int stallTimeoutMs = 0;  ///< no frame for this long -> -ETIMEDOUT; 0: 5 frame periods, >= 500 ms
};

/// What V4l2Source saw beyond SourceCounters. Totals over every start().
struct V4l2SourceStats {
  uint64_t errorBuffers = 0;        ///< V4L2_BUF_FLAG_ERROR buffers requeued unseen
  uint64_t shortBuffers = 0;        ///< buffers with fewer bytes than a frame needs
  uint64_t corruptJpeg = 0;         ///< MJPEG frames that did not decode
  uint64_t timestampsReplaced = 0;  ///< buffer timestamps not monotonic: the arrival time used
  uint64_t stalls = 0;              ///< -ETIMEDOUT returned
  uint64_t starts = 0;              ///< successful start() calls
};

/// Streams from a V4L2 capture node with a fixed ring of mmap buffers.
///
/// dequeue() hands out a view of the mmap buffer itself (GREY, YUYV) or of a per-buffer gray
/// image the MJPEG decoder wrote into (allocated in start()); the buffer goes back to the driver
/// in requeue(). Nothing between the two allocates. Returns from dequeue():
///   0          a frame
///   -EAGAIN    none within timeoutMs
///   -ETIMEDOUT none for stallTimeoutMs (the stream stalled): stop() and start() again
///   -ENODEV    the device went away (unplugged); everything is closed already, start() reopens
///   -EIO       the driver reported a fatal streaming error: stop() and start() again
///   -EPIPE     not started
/// Buffers flagged V4L2_BUF_FLAG_ERROR, short buffers and corrupt JPEGs are requeued and counted
/// in counters().errored; gaps in the driver's sequence numbers are counted in dropped. Sequence
/// numbers handed out are 64-bit and keep increasing across wraps and restarts.
class V4l2Source final : public FrameSource {
 public:
  /// Checks the configuration; opens nothing (start() does, so that a camera may come later).
  static std::unique_ptr<V4l2Source> create(V4l2SourceConfig config, std::string* error);
  ~V4l2Source() override;

  /// Opens the device (resolving the name again: a replugged camera may have a new node),
  /// selects the input, negotiates format, size and rate, applies the controls, maps the buffers
  /// and starts streaming. Returns 0 or -errno; lastError() says what failed, where and why.
  int start() override;
  void stop() override;
  int dequeue(FrameView& frame, int timeoutMs) override;
  void requeue(const FrameView& frame) override;

  /// What the driver agreed to (valid after a successful start(); before it, the request).
  SourceInfo info() const override;
  SourceCounters counters() const override { return counters_; }
  const char* describe() const override { return describe_.c_str(); }
  int maxOutstanding() const override;

  const char* lastError() const override { return lastError_.c_str(); }
  /// Things start() accepted but that differ from the request (size, rate), or empty.
  const std::string& negotiationNotes() const { return notes_; }
  V4l2SourceStats stats() const { return stats_; }
  bool isStreaming() const { return streaming_; }
  /// The open device, or nullptr: for tests and list-cameras.
  const V4l2Device* device() const { return device_.get(); }
  const V4l2SourceConfig& config() const { return config_; }

 private:
  struct Buffer {
    void* data = nullptr;
    std::size_t length = 0;
    std::vector<uint8_t> gray;  ///< MJPEG only: the decoded frame, sized in start()
  };

  explicit V4l2Source(V4l2SourceConfig config);
  int fail(int rc, const std::string& what);
  int negotiate();
  int applyControls();
  int mapBuffers();
  void teardown();
  int queueBuffer(uint32_t index);
  // Handles one dequeued buffer; returns 1 when it was refused and requeued.
  int acceptBuffer(const ::v4l2_buffer& buf, FrameView& frame, int64_t nowUtime);

  V4l2SourceConfig config_;
  std::string describe_;
  std::string lastError_;
  std::string notes_;
  std::unique_ptr<V4l2Device> device_;
  std::unique_ptr<MjpegDecoder> decoder_;
  std::vector<Buffer> buffers_;
  bool streaming_ = false;
  bool lost_ = false;
  int outstanding_ = 0;

  // Negotiated.
  uint32_t fourcc_ = 0;
  int width_ = 0, height_ = 0, stride_ = 0;
  std::size_t frameBytes_ = 0;
  double fps_ = 0;
  int64_t framePeriodUs_ = 0;
  int64_t stallTimeoutUs_ = 0;

  // Sequence and time bookkeeping.
  bool haveSequence_ = false;
  uint32_t lastSequence32_ = 0;
  uint64_t sequence64_ = 0;
  bool haveAnySequence_ = false;
  int64_t lastExposureUtime_ = 0;
  int64_t lastFrameUtime_ = 0;

  SourceCounters counters_;
  V4l2SourceStats stats_;
};

/// The V4L2 fourcc for a pixel format, 0 for those V4l2Source does not stream.
uint32_t v4l2FourccOf(PixelFormat format);

}  // namespace edgetrack
