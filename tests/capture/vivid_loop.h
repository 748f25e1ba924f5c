// SPDX-License-Identifier: Apache-2.0
// vivid's loop video for the tests in the VM: our frames out of its HDMI output, into its input.
//
// vivid (Documentation/admin-guide/media/vivid.rst, "Video, VBI and HDMI CEC Looping") copies the
// output buffer it is showing into each capture buffer when: the "Loop Video" control of the
// capture node is set, the current input and output are both HDMI, their DV timings give the same
// size, both sides use the same pixel format and field order, and the input's "DV Timings Signal
// Mode" gives a valid signal (the default). Otherwise it captures its test pattern or noise. The
// "OSD Text Mode" must be None, or it writes its counters over the looped image.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "capture/v4l2_device.h"

namespace edgetrack::test {

/// Selects vivid's HDMI input on the capture node, sets its DV timings to 1920x1080p60 (CEA-861)
/// and turns loop video on and the OSD off. Returns the input's index, or -errno with *error.
int prepareHdmiLoopCapture(int width, int height, std::string* error);

/// The daemon's configuration (TOML) for vivid's looped HDMI input at 1920x1080 GREY, as a user
/// would write it: `input` from prepareHdmiLoopCapture(), the loop and OSD controls re-applied on
/// every reopen, one 9x6 board (target 1). `extra` is appended (e.g. a [daemon] table).
std::string hdmiLoopConfig(const std::string& calibrationPath, int input, int stallTimeoutMs,
                           const std::string& extra = "");

/// vivid's video output node, streaming gray frames to its HDMI output with a ring of mmap
/// buffers. Every buffer the driver gives back is refilled with the current image and queued
/// again, so the output always shows the current image once the older buffers have drained.
class LoopOutput {
 public:
  /// Opens the output node, selects HDMI, sets the timings and GREY at width x height, maps
  /// `bufferCount` buffers. nullptr and *error on failure (*errnoOut, if given, the -errno).
  static std::unique_ptr<LoopOutput> open(int width, int height, int bufferCount,
                                          std::string* error, int* errnoOut = nullptr);
  ~LoopOutput();

  /// The image (width * height bytes, no padding; borrowed, must outlive its use) that every
  /// buffer queued from now on carries.
  void setImage(const uint8_t* gray) { image_ = gray; }
  /// Queues every buffer with the current image and starts streaming. Returns 0 or -errno.
  int start();
  /// Takes back every buffer the driver has shown and queues it again with the current image.
  /// Returns how many were requeued, or -errno (-ENODEV: vivid's disconnect; close it and open
  /// again: vivid reconnects only once every handle is closed).
  int pump();
  const std::string& path() const { return device_->path(); }

 private:
  LoopOutput() = default;
  int queue(uint32_t index);

  std::unique_ptr<V4l2Device> device_;
  struct Buffer {
    void* data = nullptr;
    std::size_t length = 0;
  };
  std::vector<Buffer> buffers_;
  int width_ = 0, height_ = 0, stride_ = 0;
  const uint8_t* image_ = nullptr;
  bool streaming_ = false;
};

}  // namespace edgetrack::test
