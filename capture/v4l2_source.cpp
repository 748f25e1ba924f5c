// SPDX-License-Identifier: Apache-2.0
// The V4L2 camera source: mmap streaming from one video capture node into FrameViews.
#include "capture/v4l2_source.h"

#include <linux/videodev2.h>
#include <poll.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "common/clock.h"

namespace edgetrack {
namespace {

// A buffer timestamp further than this from the clock is not a CLOCK_MONOTONIC exposure time of
// a frame still in the ring (a wrapped or broken driver clock): the arrival time is used instead.
constexpr int64_t kPlausibleAgeUs = 5'000'000;

std::string errnoText(int rc) { return std::strerror(-rc); }

}  // namespace

uint32_t v4l2FourccOf(PixelFormat format) {
  switch (format) {
    case PixelFormat::kGray8:
      return V4L2_PIX_FMT_GREY;
    case PixelFormat::kYuyv:
      return V4L2_PIX_FMT_YUYV;
    case PixelFormat::kMjpeg:
      return V4L2_PIX_FMT_MJPEG;
    case PixelFormat::kRgb8:
      return 0;
  }
  return 0;
}

std::unique_ptr<V4l2Source> V4l2Source::create(V4l2SourceConfig config, std::string* error) {
  const auto bad = [&](const std::string& why) -> std::unique_ptr<V4l2Source> {
    if (error) *error = "v4l2 source: " + why;
    return nullptr;
  };
  if (config.device.empty()) return bad("no device given");
  if (v4l2FourccOf(config.format) == 0) {
    return bad(std::string("pixel format ") + pixelFormatName(config.format) +
               " is not supported (GREY, YUYV or MJPG)");
  }
  if (config.width <= 0 || config.height <= 0 || config.width > 16384 || config.height > 16384) {
    return bad("width and height must be 1..16384");
  }
  if (config.format == PixelFormat::kYuyv && config.width % 2 != 0) {
    return bad("YUYV needs an even width");
  }
  if (!(config.fps >= 0) || config.fps > 10000) return bad("fps must be 0..10000");
  if (config.bufferCount < 2 || config.bufferCount > 32) return bad("buffers must be 2..32");
  if (config.stallTimeoutMs < 0) return bad("stall timeout must be >= 0");
  return std::unique_ptr<V4l2Source>(new V4l2Source(std::move(config)));
}

V4l2Source::V4l2Source(V4l2SourceConfig config)
    : config_(std::move(config)), describe_("v4l2:" + config_.device) {
  width_ = config_.width;
  height_ = config_.height;
  fps_ = config_.fps;
}

V4l2Source::~V4l2Source() { stop(); }

int V4l2Source::fail(int rc, const std::string& what) {
  lastError_ = describe_ + ": " + what;
  teardown();
  return rc;
}

int V4l2Source::start() {
  stop();
  lastError_.clear();
  notes_.clear();
  lost_ = false;
  std::string error;
  const std::string path = resolveV4l2Device(config_.device, &error);
  if (path.empty()) {
    lastError_ = "v4l2:" + config_.device + ": " + error;
    return -ENODEV;
  }
  describe_ =
      path == config_.device ? "v4l2:" + path : "v4l2:" + config_.device + " (" + path + ")";
  int openErr = 0;
  device_ = V4l2Device::open(path, &error, &openErr);
  if (!device_) {
    lastError_ = "v4l2: " + error;
    // A node that is not there (yet) is a missing camera; permissions and "busy" say more.
    return openErr == -EACCES || openErr == -EPERM || openErr == -EBUSY || openErr == -ENOTTY
               ? openErr
               : -ENODEV;
  }
  if (!device_->capability().canStreamCapture()) {
    return fail(-ENOTSUP, "card \"" + device_->capability().card +
                              "\" is not a video capture node with streaming I/O");
  }
  if (const int rc = negotiate(); rc < 0) return rc;
  if (const int rc = applyControls(); rc < 0) return rc;
  if (const int rc = mapBuffers(); rc < 0) return rc;
  for (uint32_t i = 0; i < buffers_.size(); ++i) {
    if (const int rc = queueBuffer(i); rc < 0) {
      return fail(rc, "VIDIOC_QBUF of buffer " + std::to_string(i) + ": " + errnoText(rc));
    }
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (const int rc = device_->ioctl(VIDIOC_STREAMON, &type); rc < 0) {
    return fail(rc, "VIDIOC_STREAMON: " + errnoText(rc));
  }
  streaming_ = true;
  outstanding_ = 0;
  haveSequence_ = false;  // the driver counts from 0 again; sequence64_ carries on from there
  lastFrameUtime_ = monotonicUtime();
  ++stats_.starts;
  return 0;
}

int V4l2Source::negotiate() {
  if (config_.input >= 0) {
    int input = config_.input;
    if (const int rc = device_->ioctl(VIDIOC_S_INPUT, &input); rc < 0) {
      return fail(rc, "VIDIOC_S_INPUT " + std::to_string(config_.input) + ": " + errnoText(rc));
    }
  }
  const uint32_t want = v4l2FourccOf(config_.format);
  v4l2_format f{};
  f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  f.fmt.pix.width = static_cast<uint32_t>(config_.width);
  f.fmt.pix.height = static_cast<uint32_t>(config_.height);
  f.fmt.pix.pixelformat = want;
  f.fmt.pix.field = V4L2_FIELD_NONE;
  if (const int rc = device_->ioctl(VIDIOC_S_FMT, &f); rc < 0) {
    return fail(rc, "VIDIOC_S_FMT: " + errnoText(rc));
  }
  // Read back what the driver really set: S_FMT adjusts rather than refuses.
  f = v4l2_format{};
  f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (const int rc = device_->ioctl(VIDIOC_G_FMT, &f); rc < 0) {
    return fail(rc, "VIDIOC_G_FMT: " + errnoText(rc));
  }
  if (f.fmt.pix.pixelformat != want) {
    std::string offered;
    for (const V4l2FormatInfo& fi : device_->enumerateFormats()) {
      // Appended in two steps: `"" + std::string&&` inlines to an insert at 0 that GCC 12 at -O3
      // misreads as an overlapping memcpy (a false -Wrestrict).
      if (!offered.empty()) offered += ' ';
      offered += fourccToString(fi.fourcc);
    }
    return fail(-EINVAL, "the driver does not stream " + fourccToString(want) + " (it gave " +
                             fourccToString(f.fmt.pix.pixelformat) + "; it offers " + offered +
                             ")");
  }
  if (f.fmt.pix.field != V4L2_FIELD_NONE && f.fmt.pix.field != V4L2_FIELD_ANY) {
    return fail(-EINVAL, "the driver delivers interlaced fields, which are not supported");
  }
  fourcc_ = f.fmt.pix.pixelformat;
  width_ = static_cast<int>(f.fmt.pix.width);
  height_ = static_cast<int>(f.fmt.pix.height);
  if (config_.format == PixelFormat::kMjpeg) {
    stride_ = width_;  // of the decoded gray image
    frameBytes_ = 0;
  } else {
    const int bpp = bytesPerPixel(config_.format);
    stride_ = static_cast<int>(f.fmt.pix.bytesperline);
    if (stride_ < width_ * bpp) stride_ = width_ * bpp;
    frameBytes_ = static_cast<std::size_t>(stride_) * static_cast<std::size_t>(height_);
  }
  if (width_ != config_.width || height_ != config_.height) {
    notes_ += "asked for " + std::to_string(config_.width) + "x" + std::to_string(config_.height) +
              ", the driver gave " + std::to_string(width_) + "x" + std::to_string(height_) + "; ";
  }

  v4l2_streamparm p{};
  p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (config_.fps > 0) {
    p.parm.capture.timeperframe.numerator = 1000;
    p.parm.capture.timeperframe.denominator =
        static_cast<uint32_t>(std::lround(config_.fps * 1000.0));
    // Drivers without frame-rate control refuse S_PARM; the rate read back below still tells.
    device_->ioctl(VIDIOC_S_PARM, &p);
  }
  p = v4l2_streamparm{};
  p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fps_ = 0;
  if (device_->ioctl(VIDIOC_G_PARM, &p) == 0 && p.parm.capture.timeperframe.numerator != 0) {
    fps_ = static_cast<double>(p.parm.capture.timeperframe.denominator) /
           p.parm.capture.timeperframe.numerator;
  }
  if (config_.fps > 0 && std::abs(fps_ - config_.fps) > 0.01 * config_.fps) {
    notes_ += "asked for " + std::to_string(config_.fps) + " fps, the driver runs at " +
              std::to_string(fps_) + "; ";
  }
  const double rate = fps_ > 0 ? fps_ : (config_.fps > 0 ? config_.fps : 30.0);
  framePeriodUs_ = static_cast<int64_t>(1e6 / rate);
  stallTimeoutUs_ = config_.stallTimeoutMs > 0 ? int64_t{config_.stallTimeoutMs} * 1000
                                               : std::max<int64_t>(5 * framePeriodUs_, 500'000);
  return 0;
}

int V4l2Source::applyControls() {
  const auto setChecked = [&](const V4l2ControlInfo& c, int64_t value) -> int {
    if (c.isScalar() && c.type != V4L2_CTRL_TYPE_BUTTON &&
        (value < c.minimum || value > c.maximum)) {
      return fail(-ERANGE, "control \"" + c.key + "\": " + std::to_string(value) + " is outside " +
                               std::to_string(c.minimum) + ".." + std::to_string(c.maximum));
    }
    if (const int rc = device_->setControl(c.id, value); rc < 0) {
      return fail(rc,
                  "control \"" + c.key + "\" = " + std::to_string(value) + ": " + errnoText(rc));
    }
    return 0;
  };
  const auto byId = [&](uint32_t id, V4l2ControlInfo* out) {
    for (V4l2ControlInfo& c : device_->enumerateControls()) {
      if (c.id == id) {
        *out = std::move(c);
        return true;
      }
    }
    return false;
  };
  V4l2ControlInfo c;
  if (config_.exposureUs >= 0) {
    if (byId(V4L2_CID_EXPOSURE_AUTO, &c)) {
      if (const int rc = setChecked(c, V4L2_EXPOSURE_MANUAL); rc < 0) return rc;
    }
    if (!byId(V4L2_CID_EXPOSURE_ABSOLUTE, &c)) {
      return fail(-ENOENT,
                  "exposure is configured but the camera has no exposure_time_absolute "
                  "control");
    }
    // The control's unit is 100 microseconds.
    if (const int rc = setChecked(c, (config_.exposureUs + 50) / 100); rc < 0) return rc;
  }
  if (config_.gain >= 0) {
    if (byId(V4L2_CID_AUTOGAIN, &c)) {
      if (const int rc = setChecked(c, 0); rc < 0) return rc;
    }
    if (!byId(V4L2_CID_GAIN, &c) && !byId(V4L2_CID_ANALOGUE_GAIN, &c)) {
      return fail(-ENOENT, "gain is configured but the camera has no gain control");
    }
    if (const int rc = setChecked(c, config_.gain); rc < 0) return rc;
  }
  for (const V4l2NamedControl& nc : config_.controls) {
    if (device_->findControl(nc.name, &c) < 0) {
      std::string known;
      for (const V4l2ControlInfo& k : device_->enumerateControls()) {
        known += (known.empty() ? "" : ", ") + k.key;
      }
      return fail(-ENOENT, "no control named \"" + nc.name + "\" (this camera has: " + known + ")");
    }
    if (!c.isScalar()) return fail(-EINVAL, "control \"" + c.key + "\" is not a number");
    if (const int rc = setChecked(c, nc.value); rc < 0) return rc;
  }
  return 0;
}

int V4l2Source::mapBuffers() {
  v4l2_requestbuffers req{};
  req.count = static_cast<uint32_t>(config_.bufferCount);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (const int rc = device_->ioctl(VIDIOC_REQBUFS, &req); rc < 0) {
    return fail(rc, "VIDIOC_REQBUFS: " + errnoText(rc));
  }
  if (req.count < 2) return fail(-ENOMEM, "the driver gave fewer than 2 buffers");
  buffers_.resize(req.count);
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (const int rc = device_->ioctl(VIDIOC_QUERYBUF, &b); rc < 0) {
      return fail(rc, "VIDIOC_QUERYBUF: " + errnoText(rc));
    }
    void* p =
        mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, device_->fd(), b.m.offset);
    if (p == MAP_FAILED) {
      const int rc = -errno;
      return fail(rc, "mmap of buffer " + std::to_string(i) + ": " + errnoText(rc));
    }
    buffers_[i].data = p;
    buffers_[i].length = b.length;
    if (config_.format == PixelFormat::kMjpeg) {
      buffers_[i].gray.assign(static_cast<std::size_t>(width_) * height_, 0);
    } else if (b.length < frameBytes_) {
      return fail(-EINVAL, "buffer " + std::to_string(i) + " holds " + std::to_string(b.length) +
                               " bytes, a frame needs " + std::to_string(frameBytes_));
    }
  }
  if (config_.format == PixelFormat::kMjpeg && !decoder_) {
    std::string error;
    decoder_ = MjpegDecoder::create(&error);
    if (!decoder_) return fail(-ENOMEM, error);
  }
  return 0;
}

void V4l2Source::teardown() {
  if (device_ && streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    device_->ioctl(VIDIOC_STREAMOFF, &type);
  }
  streaming_ = false;
  for (Buffer& b : buffers_) {
    if (b.data != nullptr) munmap(b.data, b.length);
    b.data = nullptr;
  }
  buffers_.clear();
  if (device_) {
    v4l2_requestbuffers req{};
    req.count = 0;
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    device_->ioctl(VIDIOC_REQBUFS, &req);
  }
  // Closing the node matters: a disconnected device only comes back once every handle is closed.
  device_.reset();
  outstanding_ = 0;
}

void V4l2Source::stop() { teardown(); }

int V4l2Source::queueBuffer(uint32_t index) {
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = index;
  return device_->ioctl(VIDIOC_QBUF, &b);
}

int V4l2Source::dequeue(FrameView& frame, int timeoutMs) {
  if (!streaming_) return lost_ ? -ENODEV : -EPIPE;
  if (outstanding_ >= maxOutstanding()) return -EBUSY;
  const int64_t deadline = monotonicUtime() + int64_t{std::max(timeoutMs, 0)} * 1000;
  for (;;) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    const int rc = device_->ioctl(VIDIOC_DQBUF, &b);
    const int64_t now = monotonicUtime();
    if (rc == 0) {
      if (b.index >= buffers_.size()) return -EIO;  // a driver bug; never index past the ring
      if (acceptBuffer(b, frame, now) == 0) return 0;
      continue;  // refused and requeued; look for the next one within the same deadline
    }
    if (rc == -ENODEV) {
      lost_ = true;
      teardown();
      return -ENODEV;
    }
    if (rc == -EIO || rc == -EPIPE) return -EIO;  // vb2 marks the queue errored: restart it
    if (rc != -EAGAIN) return rc;
    if (now - lastFrameUtime_ >= stallTimeoutUs_) {
      ++stats_.stalls;
      lastFrameUtime_ = now;  // one -ETIMEDOUT per stall period, not one per call
      return -ETIMEDOUT;
    }
    const int64_t untilStall = lastFrameUtime_ + stallTimeoutUs_ - now;
    const int64_t waitUs = std::min(deadline - now, untilStall);
    if (waitUs <= 0) return -EAGAIN;
    pollfd pfd{device_->fd(), POLLIN, 0};
    const int pr = poll(&pfd, 1, static_cast<int>((waitUs + 999) / 1000));
    if (pr < 0 && errno != EINTR) return -errno;
    // On POLLERR (queue errored or device gone) the next DQBUF says which.
  }
}

int V4l2Source::acceptBuffer(const v4l2_buffer& b, FrameView& frame, int64_t now) {
  // Sequence first: a refused buffer still used up its number, so it is not also a drop.
  uint64_t seq;
  if (haveSequence_) {
    const uint32_t delta = b.sequence - lastSequence32_;  // modulo 2^32: wraps are not gaps
    if (delta > 1) counters_.dropped += delta - 1;
    sequence64_ += delta == 0 ? 1 : delta;
  } else if (haveAnySequence_) {
    sequence64_ += 1;  // after a restart: carry on from the last number handed out
  } else {
    sequence64_ = b.sequence;
  }
  seq = sequence64_;
  haveSequence_ = true;
  haveAnySequence_ = true;
  lastSequence32_ = b.sequence;
  lastFrameUtime_ = now;

  Buffer& buf = buffers_[b.index];
  const auto refuse = [&](uint64_t& counter) {
    ++counter;
    ++counters_.errored;
    if (queueBuffer(b.index) == -ENODEV) lost_ = true;
    return 1;
  };
  if ((b.flags & V4L2_BUF_FLAG_ERROR) != 0) return refuse(stats_.errorBuffers);
  const uint8_t* pixels = static_cast<const uint8_t*>(buf.data);
  std::size_t size = b.bytesused;
  PixelFormat format = config_.format;
  if (config_.format == PixelFormat::kMjpeg) {
    if (b.bytesused == 0 || b.bytesused > buf.length ||
        decoder_->decodeToGray(pixels, b.bytesused, buf.gray.data(), width_, height_, stride_) <
            0) {
      return refuse(stats_.corruptJpeg);
    }
    pixels = buf.gray.data();
    size = buf.gray.size();
    format = PixelFormat::kGray8;
  } else if (b.bytesused < frameBytes_) {
    return refuse(stats_.shortBuffers);
  }

  // Exposure time: the buffer's CLOCK_MONOTONIC timestamp; drivers stamping the end of the frame
  // are moved back one frame period. Implausible stamps (wrapped, another clock) fall back to the
  // arrival time, so that times handed out always increase.
  int64_t ts = int64_t{b.timestamp.tv_sec} * 1'000'000 + b.timestamp.tv_usec;
  const bool monotonic =
      (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  if ((b.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) != V4L2_BUF_FLAG_TSTAMP_SRC_SOE) {
    ts -= framePeriodUs_;
  }
  if (!monotonic || ts > now || ts < now - kPlausibleAgeUs || ts <= lastExposureUtime_) {
    ++stats_.timestampsReplaced;
    ts = std::max(now - framePeriodUs_, lastExposureUtime_ + 1);
  }
  lastExposureUtime_ = ts;

  frame = FrameView{};
  frame.data = pixels;
  frame.sizeBytes = size;
  frame.width = width_;
  frame.height = height_;
  frame.strideBytes = stride_;
  frame.format = format;
  frame.sequence = seq;
  frame.exposureUtime = ts;
  frame.availableUtime = now;
  frame.slot = b.index;
  ++outstanding_;
  ++counters_.delivered;
  return 0;
}

void V4l2Source::requeue(const FrameView& frame) {
  if (outstanding_ > 0) --outstanding_;
  if (!streaming_ || frame.slot >= buffers_.size()) return;  // stopped or lost: nothing to return
  if (queueBuffer(frame.slot) == -ENODEV) lost_ = true;
}

SourceInfo V4l2Source::info() const {
  const PixelFormat out =
      config_.format == PixelFormat::kMjpeg ? PixelFormat::kGray8 : config_.format;
  return SourceInfo{width_, height_, out, fps_};
}

int V4l2Source::maxOutstanding() const {
  // Keep at least two buffers with the driver so that it never stalls for want of one.
  const int n = buffers_.empty() ? config_.bufferCount : static_cast<int>(buffers_.size());
  return std::max(1, n - 2);
}

}  // namespace edgetrack
