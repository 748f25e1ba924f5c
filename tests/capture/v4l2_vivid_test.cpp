// SPDX-License-Identifier: Apache-2.0
// Tests of V4l2Source and V4l2Device against the kernel's vivid driver: run inside the VM only.
//
// tests/vm/run_vm_tests.sh boots Debian's kernel with vivid loaded (one capture node, one output
// node; inputs webcam, TV, S-Video, HDMI) and runs this program there. On a machine without
// vivid every case fails with a message saying so rather than passing.
#include <linux/videodev2.h>
#include <signal.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "capture/v4l2_device.h"
#include "capture/v4l2_source.h"
#include "common/alloc_counter.h"
#include "common/clock.h"

namespace edgetrack {
namespace {

// Presses or sets one of vivid's controls through a handle of its own, closed again at once:
// vivid only reconnects after a disconnect when every handle is closed.
int vividControl(const std::string& name, int64_t value) {
  std::string error;
  const std::string path = resolveV4l2Device("vivid", &error);
  if (path.empty()) return -ENODEV;
  auto dev = V4l2Device::open(path, &error);
  if (!dev) return -ENODEV;
  V4l2ControlInfo c;
  if (const int rc = dev->findControl(name, &c); rc < 0) return rc;
  return dev->setControl(c.id, value);
}

V4l2SourceConfig vividConfig(PixelFormat format, int width, int height) {
  V4l2SourceConfig c;
  c.device = "vivid";
  c.input = 0;  // the webcam input: discrete sizes, a progressive image
  c.width = width;
  c.height = height;
  c.format = format;
  c.fps = 60;  // more than vivid offers at any size: the driver gives its fastest
  return c;
}

// Waits for one frame, up to `maxMs`, retrying -EAGAIN. Returns the last result.
int nextFrame(V4l2Source& dut_, FrameView& f, int maxMs = 3000) {
  const int64_t end = monotonicUtime() + int64_t{maxMs} * 1000;
  int rc;
  do {
    rc = dut_.dequeue(f, 100);
  } while (rc == -EAGAIN && monotonicUtime() < end);
  return rc;
}

class VividTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    path_ = resolveV4l2Device("vivid", &error);
    ASSERT_FALSE(path_.empty()) << "vivid is not loaded here (this test runs inside the VM of "
                                   "tests/vm/run_vm_tests.sh): "
                                << error;
    // Each case starts from vivid's defaults for the controls the fault cases touch.
    vividControl("percentage_of_dropped_buffers", 0);
    vividControl("wrap_sequence_number", 0);
    vividControl("wrap_timestamp", 0);
  }
  void start(const V4l2SourceConfig& config) {
    std::string error;
    dut_ = V4l2Source::create(config, &error);
    ASSERT_NE(dut_, nullptr) << error;
    ASSERT_EQ(dut_->start(), 0) << dut_->lastError();
  }
  std::string path_;
  std::unique_ptr<V4l2Source> dut_;
};

TEST_F(VividTest, ListsVividWithItsFormatsAndControls) {
  const auto devices = listV4l2Devices();
  const V4l2DeviceEntry* cap = nullptr;
  for (const auto& d : devices) {
    if (d.capability.driver == "vivid" && d.capability.canStreamCapture()) cap = &d;
  }
  ASSERT_NE(cap, nullptr);
  std::string error;
  auto dev = V4l2Device::open(cap->path, &error);
  ASSERT_NE(dev, nullptr) << error;
  bool grey = false, yuyv = false, sizes = false;
  for (const V4l2FormatInfo& f : dev->enumerateFormats()) {
    grey = grey || f.fourcc == V4L2_PIX_FMT_GREY;
    yuyv = yuyv || f.fourcc == V4L2_PIX_FMT_YUYV;
    for (const V4l2FrameSize& s : f.sizes) {
      sizes = sizes || (s.width == 1920 && s.height == 1080 && !s.intervals.empty());
    }
  }
  EXPECT_TRUE(grey);
  EXPECT_TRUE(yuyv);
  EXPECT_TRUE(sizes);
  V4l2ControlInfo brightness;
  ASSERT_EQ(dev->findControl("Brightness", &brightness), 0);
  EXPECT_EQ(brightness.key, "brightness");
  EXPECT_EQ(brightness.id, static_cast<uint32_t>(V4L2_CID_BRIGHTNESS));
}

TEST_F(VividTest, ResolvesByCardNameAndBusInfo) {
  std::string error;
  auto dev = V4l2Device::open(path_, &error);
  ASSERT_NE(dev, nullptr) << error;
  EXPECT_EQ(resolveV4l2Device(dev->capability().busInfo, &error), path_) << error;
  EXPECT_EQ(resolveV4l2Device(path_, &error), path_) << error;
  EXPECT_EQ(resolveV4l2Device("no such camera", &error), "");
  EXPECT_NE(error.find("vivid"), std::string::npos) << error;  // lists what is there
}

struct CaptureCase {
  PixelFormat format;
  int width, height;
};

class VividCaptureTest : public VividTest, public ::testing::WithParamInterface<CaptureCase> {};

TEST_P(VividCaptureTest, HundredFramesWithIncreasingTimesAndContiguousSequence) {
  const CaptureCase p = GetParam();
  start(vividConfig(p.format, p.width, p.height));
  const SourceInfo info = dut_->info();
  ASSERT_EQ(info.width, p.width);
  ASSERT_EQ(info.height, p.height);
  EXPECT_GT(info.nominalFps, 0);
  FrameView prev;
  for (int i = 0; i < 100; ++i) {
    FrameView f;
    ASSERT_EQ(nextFrame(*dut_, f), 0) << "frame " << i;
    EXPECT_EQ(f.format, p.format);
    EXPECT_EQ(f.width, p.width);
    EXPECT_GE(f.strideBytes, p.width * bytesPerPixel(p.format));
    EXPECT_GE(f.sizeBytes, static_cast<std::size_t>(f.strideBytes) * f.height);
    EXPECT_LE(f.exposureUtime, f.availableUtime);
    if (i > 0) {
      EXPECT_EQ(f.sequence, prev.sequence + 1) << "frame " << i;
      EXPECT_GT(f.exposureUtime, prev.exposureUtime) << "frame " << i;
    }
    if (i == 50) {
      // vivid's colour bars: the luma of a row is not constant.
      const int step = bytesPerPixel(p.format);
      int lo = 255, hi = 0;
      for (int x = 0; x < f.width; ++x) {
        lo = std::min<int>(lo, f.data[f.strideBytes * (f.height / 2) + x * step]);
        hi = std::max<int>(hi, f.data[f.strideBytes * (f.height / 2) + x * step]);
      }
      EXPECT_GT(hi - lo, 100);
    }
    prev = f;
    dut_->requeue(f);
  }
  EXPECT_EQ(dut_->counters().delivered, 100u);
  EXPECT_EQ(dut_->counters().dropped, 0u);
  EXPECT_EQ(dut_->counters().errored, 0u);
  EXPECT_EQ(dut_->stats().timestampsReplaced, 0u);  // vivid's own monotonic stamps were used
}

INSTANTIATE_TEST_SUITE_P(Formats, VividCaptureTest,
                         ::testing::Values(CaptureCase{PixelFormat::kGray8, 640, 480},
                                           CaptureCase{PixelFormat::kYuyv, 640, 480},
                                           CaptureCase{PixelFormat::kGray8, 1920, 1080},
                                           CaptureCase{PixelFormat::kYuyv, 1920, 1080}),
                         [](const auto& c) {
                           return std::string(pixelFormatName(c.param.format)) + "_" +
                                  std::to_string(c.param.width) + "x" +
                                  std::to_string(c.param.height);
                         });

TEST_F(VividTest, NothingAllocatedBetweenDequeueAndRequeue) {
  start(vividConfig(PixelFormat::kYuyv, 640, 480));
  FrameView f;
  ASSERT_EQ(nextFrame(*dut_, f), 0);
  dut_->requeue(f);
  AllocationCounter::start();
  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(nextFrame(*dut_, f), 0);
    dut_->requeue(f);
  }
  EXPECT_EQ(AllocationCounter::stop(), 0);
}

TEST_F(VividTest, MjpegIsRefusedNamingWhatTheDriverOffers) {
  // vivid has no compressed formats; MJPEG decoding is tested on the host (mjpeg_decoder_test).
  std::string error;
  dut_ = V4l2Source::create(vividConfig(PixelFormat::kMjpeg, 640, 480), &error);
  ASSERT_NE(dut_, nullptr) << error;
  EXPECT_EQ(dut_->start(), -EINVAL);
  EXPECT_NE(std::string(dut_->lastError()).find("MJPG"), std::string::npos) << dut_->lastError();
  EXPECT_NE(std::string(dut_->lastError()).find("YUYV"), std::string::npos) << dut_->lastError();
}

TEST_F(VividTest, GainAndNamedControlsAreAppliedAndReadBack) {
  V4l2SourceConfig c = vividConfig(PixelFormat::kGray8, 640, 480);
  c.gain = 42;
  c.controls = {{"brightness", 200}, {"Contrast", 90}};
  start(c);
  int64_t v = 0;
  ASSERT_EQ(dut_->device()->getControl(V4L2_CID_AUTOGAIN, &v), 0);
  EXPECT_EQ(v, 0);
  ASSERT_EQ(dut_->device()->getControl(V4L2_CID_GAIN, &v), 0);
  EXPECT_EQ(v, 42);
  ASSERT_EQ(dut_->device()->getControl(V4L2_CID_BRIGHTNESS, &v), 0);
  EXPECT_EQ(v, 200);
  ASSERT_EQ(dut_->device()->getControl(V4L2_CID_CONTRAST, &v), 0);
  EXPECT_EQ(v, 90);
  // Re-applied on every start, e.g. after a reconnect.
  vividControl("brightness", 10);
  dut_->stop();
  ASSERT_EQ(dut_->start(), 0) << dut_->lastError();
  ASSERT_EQ(dut_->device()->getControl(V4L2_CID_BRIGHTNESS, &v), 0);
  EXPECT_EQ(v, 200);
  vividControl("brightness", 128);
  vividControl("contrast", 128);
  vividControl("gain_automatic", 1);
}

TEST_F(VividTest, UnknownOrOutOfRangeControlsFailTheStartWithAReason) {
  V4l2SourceConfig c = vividConfig(PixelFormat::kGray8, 640, 480);
  c.controls = {{"brightnes", 1}};
  std::string error;
  dut_ = V4l2Source::create(c, &error);
  ASSERT_NE(dut_, nullptr);
  EXPECT_EQ(dut_->start(), -ENOENT);
  EXPECT_NE(std::string(dut_->lastError()).find("brightnes"), std::string::npos)
      << dut_->lastError();
  EXPECT_NE(std::string(dut_->lastError()).find("brightness"), std::string::npos)
      << dut_->lastError();
  EXPECT_EQ(dut_->device(), nullptr);  // closed again

  c.controls = {{"brightness", 1000}};
  dut_ = V4l2Source::create(c, &error);
  EXPECT_EQ(dut_->start(), -ERANGE);
  EXPECT_NE(std::string(dut_->lastError()).find("0..255"), std::string::npos) << dut_->lastError();

  // vivid's webcam has no exposure control: asking for one must not pass silently.
  c.controls.clear();
  c.exposureUs = 10000;
  dut_ = V4l2Source::create(c, &error);
  EXPECT_EQ(dut_->start(), -ENOENT);
  EXPECT_NE(std::string(dut_->lastError()).find("exposure"), std::string::npos)
      << dut_->lastError();
}

TEST_F(VividTest, ErrorFlaggedBufferIsRequeuedAndCountedNotDelivered) {
  start(vividConfig(PixelFormat::kGray8, 640, 480));
  FrameView f;
  ASSERT_EQ(nextFrame(*dut_, f), 0);
  dut_->requeue(f);
  ASSERT_EQ(vividControl("inject_v4l2_buf_flag_error", 1), 0);
  uint64_t last = f.sequence, gaps = 0;
  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(nextFrame(*dut_, f), 0);
    gaps += f.sequence - last - 1;
    last = f.sequence;
    dut_->requeue(f);
  }
  EXPECT_EQ(dut_->stats().errorBuffers, 1u);
  EXPECT_EQ(dut_->counters().errored, 1u);
  // Its number is skipped and counted once, as errored, not also as a drop. (vivid may also
  // drop a frame of its own when the emulated CPU falls behind: those are the drops.)
  EXPECT_EQ(gaps, dut_->counters().errored + dut_->counters().dropped);
}

TEST_F(VividTest, DroppedBuffersShowAsSequenceGapsAndAreCounted) {
  V4l2SourceConfig c = vividConfig(PixelFormat::kGray8, 640, 480);
  c.stallTimeoutMs = 3000;  // runs of dropped frames are no stall here
  start(c);
  ASSERT_EQ(vividControl("percentage_of_dropped_buffers", 50), 0);
  FrameView f;
  ASSERT_EQ(nextFrame(*dut_, f), 0);
  uint64_t last = f.sequence, gaps = 0;
  const uint64_t droppedBefore = dut_->counters().dropped;
  dut_->requeue(f);
  for (int i = 0; i < 30; ++i) {
    ASSERT_EQ(nextFrame(*dut_, f), 0);
    gaps += f.sequence - last - 1;
    last = f.sequence;
    dut_->requeue(f);
  }
  EXPECT_GT(gaps, 0u);
  EXPECT_EQ(dut_->counters().dropped - droppedBefore, gaps);
  EXPECT_EQ(dut_->counters().errored, 0u);
}

TEST_F(VividTest, NoFramesAtAllIsAStallAfterTheTimeoutAndFramesResumeAfter) {
  V4l2SourceConfig c = vividConfig(PixelFormat::kGray8, 640, 480);
  c.stallTimeoutMs = 600;
  start(c);
  FrameView f;
  ASSERT_EQ(nextFrame(*dut_, f), 0);
  dut_->requeue(f);
  ASSERT_EQ(vividControl("percentage_of_dropped_buffers", 100), 0);
  const int64_t t0 = monotonicUtime();
  int rc;
  do {
    rc = dut_->dequeue(f, 100);
    if (rc == 0) dut_->requeue(f);  // frames already in flight
  } while ((rc == -EAGAIN || rc == 0) && monotonicUtime() - t0 < 5'000'000);
  EXPECT_EQ(rc, -ETIMEDOUT);
  EXPECT_EQ(dut_->stats().stalls, 1u);
  ASSERT_EQ(vividControl("percentage_of_dropped_buffers", 0), 0);
  EXPECT_EQ(nextFrame(*dut_, f), 0);
}

TEST_F(VividTest, FatalStreamingErrorIsEioAndARestartRecovers) {
  start(vividConfig(PixelFormat::kYuyv, 640, 480));
  FrameView f;
  ASSERT_EQ(nextFrame(*dut_, f), 0);
  const uint64_t before = f.sequence;
  dut_->requeue(f);
  ASSERT_EQ(vividControl("inject_fatal_streaming_error", 1), 0);
  int rc;
  do {
    rc = nextFrame(*dut_, f);
    if (rc == 0) dut_->requeue(f);
  } while (rc == 0);
  EXPECT_EQ(rc, -EIO);
  dut_->stop();
  ASSERT_EQ(dut_->start(), 0) << dut_->lastError();
  ASSERT_EQ(nextFrame(*dut_, f), 0);
  EXPECT_GT(f.sequence, before);  // numbers keep increasing across the restart
  dut_->requeue(f);
}

TEST_F(VividTest, DisconnectIsEnodevClosesEverythingAndTheCameraComesBack) {
  start(vividConfig(PixelFormat::kGray8, 640, 480));
  FrameView f;
  ASSERT_EQ(nextFrame(*dut_, f), 0);
  const uint64_t before = f.sequence;
  dut_->requeue(f);
  ASSERT_EQ(vividControl("disconnect", 1), 0);
  int rc;
  do {
    rc = nextFrame(*dut_, f);
    if (rc == 0) dut_->requeue(f);
  } while (rc == 0);
  EXPECT_EQ(rc, -ENODEV);
  EXPECT_FALSE(dut_->isStreaming());
  EXPECT_EQ(dut_->device(), nullptr);  // the node is closed, so vivid can reconnect
  EXPECT_EQ(dut_->dequeue(f, 10), -ENODEV);
  // Reopen with a short backoff, as the daemon does.
  int startRc = -1;
  for (int attempt = 0; attempt < 20 && startRc != 0; ++attempt) {
    startRc = dut_->start();
    if (startRc != 0) usleep(100'000);
  }
  ASSERT_EQ(startRc, 0) << dut_->lastError();
  ASSERT_EQ(nextFrame(*dut_, f), 0);
  EXPECT_GT(f.sequence, before);
  dut_->requeue(f);
}

class VividIoctlErrorTest : public VividTest, public ::testing::WithParamInterface<const char*> {};

TEST_P(VividIoctlErrorTest, InjectedErrorFailsOneStartWithTheIoctlNamedAndTheNextWorks) {
  std::string error;
  dut_ = V4l2Source::create(vividConfig(PixelFormat::kGray8, 640, 480), &error);
  ASSERT_NE(dut_, nullptr);
  const std::string control = std::string("inject_vidioc_") + GetParam() + "_error";
  ASSERT_EQ(vividControl(control, 1), 0);
  EXPECT_LT(dut_->start(), 0);
  std::string upper = GetParam();
  for (char& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  EXPECT_NE(std::string(dut_->lastError()).find("VIDIOC_" + upper), std::string::npos)
      << dut_->lastError();
  EXPECT_FALSE(dut_->isStreaming());
  ASSERT_EQ(dut_->start(), 0) << dut_->lastError();
  FrameView f;
  EXPECT_EQ(nextFrame(*dut_, f), 0);
  dut_->requeue(f);
}

INSTANTIATE_TEST_SUITE_P(Ioctls, VividIoctlErrorTest,
                         ::testing::Values("reqbufs", "qbuf", "streamon"));

TEST_F(VividTest, SequenceWrapKeepsNumbersContiguous) {
  ASSERT_EQ(vividControl("wrap_sequence_number", 1), 0);
  start(vividConfig(PixelFormat::kGray8, 640, 480));
  FrameView f;
  ASSERT_EQ(nextFrame(*dut_, f), 0);
  const uint64_t first = f.sequence;
  std::printf("sequence wrap: first sequence 0x%llx\n", static_cast<unsigned long long>(first));
  uint64_t last = first;
  dut_->requeue(f);
  // vivid starts 128 frames before the 32-bit wrap.
  while (last <= 0xffffffffull + 3 && last - first < 400) {
    ASSERT_EQ(nextFrame(*dut_, f), 0);
    EXPECT_EQ(f.sequence, last + 1);
    last = f.sequence;
    dut_->requeue(f);
  }
  EXPECT_GT(last, 0xffffffffull);  // crossed the driver's 32-bit wrap without a jump
  EXPECT_EQ(dut_->counters().dropped, 0u);
}

class VividTimeWrapTest : public VividTest, public ::testing::WithParamInterface<int> {};

TEST_P(VividTimeWrapTest, WrappedDriverTimestampsNeverGoBackwards) {
  ASSERT_EQ(vividControl("wrap_timestamp", GetParam()), 0);
  start(vividConfig(PixelFormat::kGray8, 640, 480));
  FrameView f;
  int64_t last = 0;
  for (int i = 0; i < 40; ++i) {
    ASSERT_EQ(nextFrame(*dut_, f), 0);
    EXPECT_GT(f.exposureUtime, last);
    EXPECT_LE(f.exposureUtime, f.availableUtime);
    EXPECT_GT(f.exposureUtime, f.availableUtime - 5'000'000);  // on our clock, not the driver's
    last = f.exposureUtime;
    dut_->requeue(f);
  }
  std::printf("timestamp wrap %d: %llu of 40 timestamps replaced\n", GetParam(),
              static_cast<unsigned long long>(dut_->stats().timestampsReplaced));
}

INSTANTIATE_TEST_SUITE_P(Modes, VividTimeWrapTest, ::testing::Values(1, 2));

void onAlarm(int) {}

TEST_F(VividTest, SignalsDuringTheWaitAreRetriedNotReturned) {
  struct sigaction sa {};
  sa.sa_handler = onAlarm;  // no SA_RESTART: poll() and ioctl() see EINTR
  sigaction(SIGALRM, &sa, nullptr);
  itimerval every3ms{{0, 3000}, {0, 3000}};
  setitimer(ITIMER_REAL, &every3ms, nullptr);
  start(vividConfig(PixelFormat::kGray8, 640, 480));
  for (int i = 0; i < 15; ++i) {
    FrameView f;
    const int rc = nextFrame(*dut_, f);
    EXPECT_EQ(rc, 0) << std::strerror(-rc);
    if (rc == 0) dut_->requeue(f);
  }
  itimerval off{};
  setitimer(ITIMER_REAL, &off, nullptr);
  signal(SIGALRM, SIG_DFL);
}

}  // namespace
}  // namespace edgetrack
