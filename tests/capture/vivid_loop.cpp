// SPDX-License-Identifier: Apache-2.0
// vivid's loop video for the tests in the VM: our frames out of its HDMI output, into its input.
#include "tests/capture/vivid_loop.h"

#include <linux/videodev2.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace edgetrack::test {
namespace {

std::string errnoText(int rc) { return std::strerror(-rc); }

// CEA-861 1920x1080p60 (VIC 16), as V4L2_DV_BT_CEA_1920X1080P60 in <linux/v4l2-dv-timings.h>,
// written out because that macro's designated initialisers are C, not C++.
v4l2_dv_timings timings1080p60() {
  v4l2_dv_timings t{};
  t.type = V4L2_DV_BT_656_1120;
  t.bt.width = 1920;
  t.bt.height = 1080;
  t.bt.interlaced = 0;
  t.bt.polarities = V4L2_DV_HSYNC_POS_POL | V4L2_DV_VSYNC_POS_POL;
  t.bt.pixelclock = 148500000;
  t.bt.hfrontporch = 88;
  t.bt.hsync = 44;
  t.bt.hbackporch = 148;
  t.bt.vfrontporch = 4;
  t.bt.vsync = 5;
  t.bt.vbackporch = 36;
  t.bt.standards = V4L2_DV_BT_STD_CEA861;
  t.bt.flags = V4L2_DV_FL_CAN_REDUCE_FPS | V4L2_DV_FL_IS_CE_VIDEO;
  return t;
}

// Index of the first input (capture) or output whose name contains "HDMI"; -ENOENT if none.
int findHdmi(const V4l2Device& dev, bool output) {
  for (uint32_t i = 0; i < 16; ++i) {
    if (output) {
      v4l2_output o{};
      o.index = i;
      if (dev.ioctl(VIDIOC_ENUMOUTPUT, &o) < 0) break;
      if (std::strstr(reinterpret_cast<const char*>(o.name), "HDMI")) return static_cast<int>(i);
    } else {
      v4l2_input in{};
      in.index = i;
      if (dev.ioctl(VIDIOC_ENUMINPUT, &in) < 0) break;
      if (std::strstr(reinterpret_cast<const char*>(in.name), "HDMI")) return static_cast<int>(i);
    }
  }
  return -ENOENT;
}

int setControl(const V4l2Device& dev, const std::string& name, int64_t value, std::string* error) {
  V4l2ControlInfo c;
  int rc = dev.findControl(name, &c);
  if (rc == 0) rc = dev.setControl(c.id, value);
  if (rc < 0) *error = dev.path() + ": control " + name + ": " + errnoText(rc);
  return rc;
}

}  // namespace

int prepareHdmiLoopCapture(int width, int height, std::string* error) {
  if (width != 1920 || height != 1080) {
    *error = "only 1920x1080 timings are written here";
    return -EINVAL;
  }
  const std::string path = resolveV4l2Device("vivid", error);
  if (path.empty()) return -ENODEV;
  int rc = 0;
  auto dev = V4l2Device::open(path, error, &rc);
  if (!dev) return rc;
  const int input = findHdmi(*dev, false);
  if (input < 0) {
    *error = path + ": vivid has no HDMI input (node_types / input_types)";
    return input;
  }
  int index = input;
  if ((rc = dev->ioctl(VIDIOC_S_INPUT, &index)) < 0) {
    *error = path + ": VIDIOC_S_INPUT: " + errnoText(rc);
    return rc;
  }
  v4l2_dv_timings t = timings1080p60();
  if ((rc = dev->ioctl(VIDIOC_S_DV_TIMINGS, &t)) < 0) {
    *error = path + ": VIDIOC_S_DV_TIMINGS 1080p60: " + errnoText(rc);
    return rc;
  }
  if ((rc = setControl(*dev, "loop_video", 1, error)) < 0) return rc;
  if ((rc = setControl(*dev, "osd_text_mode", 2, error)) < 0) return rc;  // 2: "None"
  return input;
}

std::string hdmiLoopConfig(const std::string& calibrationPath, int input, int stallTimeoutMs,
                           const std::string& extra) {
  return "[camera]\ncalibration = \"" + calibrationPath + "\"\n" +
         "[source]\nkind = \"v4l2\"\n[source.v4l2]\ndevice = \"vivid\"\nwidth = 1920\n"
         "height = 1080\nfps = 60\npixel_format = \"GREY\"\ninput = " +
         std::to_string(input) + "\nstall_timeout_ms = " + std::to_string(stallTimeoutMs) +
         "\n[source.v4l2.controls]\nloop_video = 1\nosd_text_mode = 2\n"
         "[[target]]\nid = 1\n" +
         extra;
}

std::unique_ptr<LoopOutput> LoopOutput::open(int width, int height, int bufferCount,
                                             std::string* error, int* errnoOut) {
  int rcStore = 0;
  int& rc = errnoOut != nullptr ? *errnoOut : rcStore;
  rc = -ENODEV;
  std::string path;
  for (const V4l2DeviceEntry& e : listV4l2Devices()) {
    if (e.capability.driver == "vivid" && (e.capability.deviceCaps & V4L2_CAP_VIDEO_OUTPUT) &&
        (e.capability.deviceCaps & V4L2_CAP_STREAMING)) {
      path = e.path;
      break;
    }
  }
  if (path.empty()) {
    *error = "vivid has no video output node here (node_types bit 8)";
    return nullptr;
  }
  std::unique_ptr<LoopOutput> out(new LoopOutput);
  out->device_ = V4l2Device::open(path, error, &rc);
  if (!out->device_) return nullptr;
  const V4l2Device& dev = *out->device_;
  const auto failed = [&](int r, const std::string& what) {
    rc = r;
    *error = path + ": " + what + ": " + errnoText(r);
    return nullptr;
  };
  int index = findHdmi(dev, true);
  if (index < 0) return failed(index, "no HDMI output");
  if (const int r = dev.ioctl(VIDIOC_S_OUTPUT, &index); r < 0) return failed(r, "VIDIOC_S_OUTPUT");
  v4l2_dv_timings t = timings1080p60();
  if (const int r = dev.ioctl(VIDIOC_S_DV_TIMINGS, &t); r < 0) {
    return failed(r, "VIDIOC_S_DV_TIMINGS 1080p60");
  }
  v4l2_format f{};
  f.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  f.fmt.pix.width = static_cast<uint32_t>(width);
  f.fmt.pix.height = static_cast<uint32_t>(height);
  f.fmt.pix.pixelformat = V4L2_PIX_FMT_GREY;
  f.fmt.pix.field = V4L2_FIELD_NONE;
  if (const int r = dev.ioctl(VIDIOC_S_FMT, &f); r < 0) return failed(r, "VIDIOC_S_FMT");
  if (f.fmt.pix.pixelformat != V4L2_PIX_FMT_GREY || static_cast<int>(f.fmt.pix.width) != width ||
      static_cast<int>(f.fmt.pix.height) != height || f.fmt.pix.field != V4L2_FIELD_NONE) {
    rc = -EINVAL;
    *error = path + ": the output took " + fourccToString(f.fmt.pix.pixelformat) + " " +
             std::to_string(f.fmt.pix.width) + "x" + std::to_string(f.fmt.pix.height) + " field " +
             std::to_string(f.fmt.pix.field) + ", not GREY " + std::to_string(width) + "x" +
             std::to_string(height) + " progressive";
    return nullptr;
  }
  out->width_ = width;
  out->height_ = height;
  out->stride_ = static_cast<int>(f.fmt.pix.bytesperline);
  v4l2_requestbuffers req{};
  req.count = static_cast<uint32_t>(bufferCount);
  req.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  req.memory = V4L2_MEMORY_MMAP;
  if (const int r = dev.ioctl(VIDIOC_REQBUFS, &req); r < 0) return failed(r, "VIDIOC_REQBUFS");
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (const int r = dev.ioctl(VIDIOC_QUERYBUF, &b); r < 0) return failed(r, "VIDIOC_QUERYBUF");
    void* p = mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, dev.fd(), b.m.offset);
    if (p == MAP_FAILED) return failed(-errno, "mmap");
    out->buffers_.push_back({p, b.length});
  }
  rc = 0;
  return out;
}

LoopOutput::~LoopOutput() {
  if (streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    device_->ioctl(VIDIOC_STREAMOFF, &type);
  }
  for (const Buffer& b : buffers_) munmap(b.data, b.length);
}

int LoopOutput::queue(uint32_t index) {
  const Buffer& buf = buffers_[index];
  auto* dst = static_cast<uint8_t*>(buf.data);
  for (int y = 0; y < height_; ++y) {
    std::memcpy(dst + static_cast<std::ptrdiff_t>(y) * stride_,
                image_ + static_cast<std::ptrdiff_t>(y) * width_, static_cast<std::size_t>(width_));
  }
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = index;
  b.bytesused = static_cast<uint32_t>(stride_ * height_);
  b.field = V4L2_FIELD_NONE;
  return device_->ioctl(VIDIOC_QBUF, &b);
}

int LoopOutput::start() {
  if (image_ == nullptr) return -EINVAL;
  for (uint32_t i = 0; i < buffers_.size(); ++i) {
    if (const int rc = queue(i); rc < 0) return rc;
  }
  int type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  if (const int rc = device_->ioctl(VIDIOC_STREAMON, &type); rc < 0) return rc;
  streaming_ = true;
  return 0;
}

int LoopOutput::pump() {
  int requeued = 0;
  for (;;) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    b.memory = V4L2_MEMORY_MMAP;
    const int rc = device_->ioctl(VIDIOC_DQBUF, &b);  // the node is non-blocking
    if (rc == -EAGAIN) return requeued;
    if (rc < 0) return rc;
    if (const int q = queue(b.index); q < 0) return q;
    ++requeued;
  }
}

}  // namespace edgetrack::test
