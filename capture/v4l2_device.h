// SPDX-License-Identifier: Apache-2.0
// One V4L2 video device node: its ioctls, formats, controls, and how to find it by name.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/unique_fd.h"

namespace edgetrack {

struct V4l2Capability {
  std::string driver;
  std::string card;
  std::string busInfo;
  uint32_t deviceCaps = 0;  ///< V4L2_CAP_* of this node (not of the whole device)
  /// Single-planar video capture with streaming I/O: what V4l2Source needs.
  bool canStreamCapture() const;
};

/// One frame interval, in seconds per frame (numerator / denominator).
struct V4l2Interval {
  uint32_t numerator = 0;
  uint32_t denominator = 0;
  double fps() const { return numerator == 0 ? 0 : static_cast<double>(denominator) / numerator; }
};

struct V4l2FrameSize {
  int width = 0;  ///< for stepwise sizes: the largest
  int height = 0;
  bool stepwise = false;  ///< continuous or stepwise: minWidth..width, minHeight..height
  int minWidth = 0;
  int minHeight = 0;
  std::vector<V4l2Interval> intervals;  ///< discrete intervals; empty if the driver lists none
};

struct V4l2FormatInfo {
  uint32_t fourcc = 0;
  std::string description;
  bool compressed = false;
  std::vector<V4l2FrameSize> sizes;
};

struct V4l2ControlInfo {
  uint32_t id = 0;
  std::string name;   ///< as the driver spells it ("Exposure Time, Absolute")
  std::string key;    ///< v4l2-ctl's spelling ("exposure_time_absolute"), see controlKey()
  uint32_t type = 0;  ///< V4L2_CTRL_TYPE_*
  int64_t minimum = 0, maximum = 0, step = 0, defaultValue = 0;
  int64_t value = 0;   ///< current value; 0 for write-only and compound controls
  uint32_t flags = 0;  ///< V4L2_CTRL_FLAG_*
  std::vector<std::pair<int64_t, std::string>> menu;  ///< menu entries (index, name)
  /// Controls we can set with an integer: int, bool, menu, integer menu, int64, bitmask, button.
  bool isScalar() const;
};

/// An open V4L2 device node. Owns its file descriptor; move-only through unique_ptr.
///
/// ioctl() returns 0 or -errno and never logs: the caller knows which device and operation failed
/// and says so. EINTR is retried; every other error, EAGAIN included, is the caller's to handle.
class V4l2Device {
 public:
  /// Opens `path` non-blocking and queries its capabilities. Fails (nullptr, *error set) when the
  /// node cannot be opened or is not a V4L2 device; *errnoOut (if given) gets the -errno.
  static std::unique_ptr<V4l2Device> open(const std::string& path, std::string* error,
                                          int* errnoOut = nullptr);

  int ioctl(unsigned long request, void* arg) const;
  int fd() const { return fd_.get(); }
  const std::string& path() const { return path_; }
  const V4l2Capability& capability() const { return capability_; }

  /// Capture formats with their sizes and intervals (allocates: not for the frame path).
  std::vector<V4l2FormatInfo> enumerateFormats() const;
  /// All controls that are not disabled, with current values (allocates: not for the frame path).
  std::vector<V4l2ControlInfo> enumerateControls() const;
  /// Finds a control by the driver's name (case-insensitive) or by its controlKey(). Returns 0,
  /// or -ENOENT.
  int findControl(const std::string& name, V4l2ControlInfo* out) const;
  /// Sets one control through VIDIOC_S_EXT_CTRLS (so 64-bit controls work). Returns 0 or -errno.
  int setControl(uint32_t id, int64_t value) const;
  /// Reads one control's current value. Returns 0 or -errno.
  int getControl(uint32_t id, int64_t* value) const;

 private:
  V4l2Device(UniqueFd fd, std::string path) : fd_(std::move(fd)), path_(std::move(path)) {}

  UniqueFd fd_;
  std::string path_;
  V4l2Capability capability_;
};

/// "YUYV" for V4L2_PIX_FMT_YUYV; non-printable bytes become '.'.
std::string fourccToString(uint32_t fourcc);
/// The fourcc of a four-character code; 0 if `code` is not four characters.
uint32_t fourccFromString(const std::string& code);
/// v4l2-ctl's key for a control name: lower case, runs of other characters become one '_',
/// no leading or trailing '_' ("Exposure Time, Absolute" -> "exposure_time_absolute").
std::string controlKey(const std::string& name);

struct V4l2DeviceEntry {
  std::string path;  ///< /dev/videoN
  V4l2Capability capability;
  std::vector<std::string> byIdNames;    ///< names in /dev/v4l/by-id that point at path
  std::vector<std::string> byPathNames;  ///< names in /dev/v4l/by-path that point at path
};

/// Every /dev/video* node that answers VIDIOC_QUERYCAP, in numeric order. `devDir` is for tests.
std::vector<V4l2DeviceEntry> listV4l2Devices(const std::string& devDir = "/dev");

/// Resolves what a user wrote to a device path. Accepted, in this order: a path ("/dev/video0",
/// "/dev/v4l/by-id/usb-..."), a name in /dev/v4l/by-id or /dev/v4l/by-path, or the card name or
/// bus info of exactly one capture device ("vivid", "usb-0000:00:14.0-1"). Fails with a message
/// listing what is there when nothing or more than one device matches.
std::string resolveV4l2Device(const std::string& spec, std::string* error,
                              const std::string& devDir = "/dev");

}  // namespace edgetrack
