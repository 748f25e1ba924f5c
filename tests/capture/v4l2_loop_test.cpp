// SPDX-License-Identifier: Apache-2.0
// End to end through a real driver: rendered frames out of vivid's HDMI output, looped into its
// HDMI input, captured by the daemon's V4L2 source and posed by the daemon's tracker.
//
// Runs inside the VM (tests/vm/run_vm_tests.sh) on the scene capture_loop_frames rendered on the
// host: /data (or $EDGETRACK_LOOP_DATA) holds frame_NNNN.pgm, truth.txt, host_poses.txt (the same
// frames fed directly to the tracker on the host) and camera.yaml. Elsewhere it fails saying so.
//
//   capture_v4l2_loop_test [gtest flags]      the test
//   capture_v4l2_loop_test --feed FRAME.pgm   keeps FRAME on vivid's HDMI output until SIGTERM,
//                                             restarting after vivid's faults or on SIGUSR1
//                                             (the daemon test's camera image)
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apps/common/config.h"
#include "apps/common/setup.h"
#include "common/clock.h"
#include "tests/capture/loop_scene.h"
#include "tests/capture/still_tracker.h"
#include "tests/capture/vivid_loop.h"

namespace edgetrack {
namespace {

constexpr int kWidth = 1920;
constexpr int kHeight = 1080;

std::string dataDir() {
  const char* d = std::getenv("EDGETRACK_LOOP_DATA");
  return d != nullptr ? d : "/data";
}

bool sameImage(const FrameView& f, const test::GrayImage& im) {
  if (f.width != im.width || f.height != im.height) return false;
  for (int y = 0; y < f.height; ++y) {
    if (std::memcmp(f.data + static_cast<std::ptrdiff_t>(y) * f.strideBytes,
                    im.pixels.data() + static_cast<std::ptrdiff_t>(y) * im.width,
                    static_cast<std::size_t>(im.width)) != 0)
      return false;
  }
  return true;
}

// Mean absolute difference, for the message when a frame never arrives intact.
double meanAbsDiff(const FrameView& f, const test::GrayImage& im) {
  if (f.width != im.width || f.height != im.height) return 255;
  double sum = 0;
  for (int y = 0; y < f.height; ++y) {
    for (int x = 0; x < f.width; ++x) {
      sum += std::abs(int{f.data[static_cast<std::ptrdiff_t>(y) * f.strideBytes + x]} -
                      int{im.pixels[static_cast<std::size_t>(y) * im.width + x]});
    }
  }
  return sum / (static_cast<double>(f.width) * f.height);
}

class LoopVideoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    const std::string dir = dataDir();
    ASSERT_TRUE(test::readPoseRows(dir + "/" + test::kTruthFile, &truth_, &error))
        << error
        << " (this test runs inside the VM of tests/vm/run_vm_tests.sh, on the scene "
           "capture_loop_frames writes)";
    ASSERT_TRUE(test::readPoseRows(dir + "/" + test::kHostPosesFile, &host_, &error)) << error;
    ASSERT_EQ(truth_.size(), host_.size());
    ASSERT_GE(truth_.size(), 2u);
    for (std::size_t i = 0; i < truth_.size(); ++i) {
      test::GrayImage im;
      ASSERT_TRUE(test::readPgm(test::framePath(dir, static_cast<int>(i)), &im, &error)) << error;
      ASSERT_EQ(im.width, kWidth);
      ASSERT_EQ(im.height, kHeight);
      frames_.push_back(std::move(im));
    }
  }
  std::vector<test::PoseRow> truth_, host_;
  std::vector<test::GrayImage> frames_;
};

TEST_F(LoopVideoTest, FramesThroughTheHdmiLoopArePosedAsWhenFedDirectly) {
  std::string error;
  const int input = test::prepareHdmiLoopCapture(kWidth, kHeight, &error);
  ASSERT_GE(input, 0) << error;
  auto output = test::LoopOutput::open(kWidth, kHeight, 3, &error);
  ASSERT_NE(output, nullptr) << error;
  output->setImage(frames_[0].pixels.data());
  ASSERT_EQ(output->start(), 0);

  // The daemon's source from the daemon's configuration (the supervised V4L2 source); its
  // targets with frames taken one by one (makeStillTracker says why).
  auto config = parseConfig(test::hdmiLoopConfig(dataDir() + "/" + test::kCameraFile, input, 3000),
                            "(loop)", &error);
  ASSERT_TRUE(config) << error;
  auto parts = buildPipelineParts(*config, &error);
  ASSERT_NE(parts, nullptr) << error;
  auto tracker = test::makeStillTracker(*config, parts->camera, &error);
  ASSERT_NE(tracker, nullptr) << error;
  auto direct = test::makeStillTracker(*config, parts->camera, &error);  // for frames in memory
  ASSERT_NE(direct, nullptr) << error;
  FrameSource& source = *parts->source;
  ASSERT_EQ(source.start(), 0);

  const int n = static_cast<int>(frames_.size());
  std::vector<test::PoseRow> loop(static_cast<std::size_t>(n)), inVm(static_cast<std::size_t>(n));
  std::vector<bool> arrived(static_cast<std::size_t>(n), false);
  int otherFrames = 0;
  double lastDiff = -1;
  TrackResult result;
  const int64_t t0 = monotonicUtime();
  for (int k = 0; k < n; ++k) {
    output->setImage(frames_[static_cast<std::size_t>(k)].pixels.data());
    const int64_t deadline = monotonicUtime() + 20'000'000;
    while (!arrived[static_cast<std::size_t>(k)] && monotonicUtime() < deadline) {
      ASSERT_GE(output->pump(), 0);
      FrameView f;
      const int rc = source.dequeue(f, 20);
      if (rc == -EAGAIN) continue;
      ASSERT_EQ(rc, 0) << std::strerror(-rc);
      FrameLease lease(source, f);
      if (!sameImage(f, frames_[static_cast<std::size_t>(k)])) {
        // The previous image still draining from the output's queue, or vivid's own pattern.
        lastDiff = meanAbsDiff(f, frames_[static_cast<std::size_t>(k)]);
        ++otherFrames;
        continue;
      }
      arrived[static_cast<std::size_t>(k)] = true;
      const int trackRc = tracker->process(f, result);
      const TargetObservation& o = result.targets[0];
      loop[static_cast<std::size_t>(k)] = {k, trackRc == 0 && o.found, o.pose,
                                           o.reprojectionErrorPx};
      // The same bytes and frame data, straight from memory into a tracker of its own.
      FrameView mem = f;
      mem.data = frames_[static_cast<std::size_t>(k)].pixels.data();
      mem.strideBytes = kWidth;
      mem.sizeBytes = frames_[static_cast<std::size_t>(k)].pixels.size();
      const int directRc = direct->process(mem, result);
      inVm[static_cast<std::size_t>(k)] = {k, directRc == 0 && result.targets[0].found,
                                           result.targets[0].pose,
                                           result.targets[0].reprojectionErrorPx};
    }
    ASSERT_TRUE(arrived[static_cast<std::size_t>(k)])
        << "frame " << k << " never came back through the loop intact in 20 s (last frame seen "
        << "differs by " << lastDiff << " grey levels on average)";
  }
  const double seconds = (monotonicUtime() - t0) * 1e-6;
  source.stop();

  double maxLoopVsHostMm = 0, maxLoopVsHostDeg = 0, maxTruthMm = 0, maxTruthDeg = 0;
  double maxHostTruthMm = 0, maxHostTruthDeg = 0;
  int found = 0;
  for (int k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    SCOPED_TRACE("frame " + std::to_string(k));
    ASSERT_EQ(loop[i].found, host_[i].found);
    ASSERT_EQ(loop[i].found, inVm[i].found);
    if (!loop[i].found) continue;
    ++found;
    // Same bytes, same CPU: the driver path changes nothing at all.
    EXPECT_EQ(loop[i].pose.positionM, inVm[i].pose.positionM);
    EXPECT_EQ(loop[i].pose.orientation.coeffs(), inVm[i].pose.orientation.coeffs());
    // The host's CPU (another SIMD path in OpenCV) may differ in the last bits only.
    const double dMm = 1e3 * test::positionErrorM(loop[i].pose, host_[i].pose);
    const double dDeg = test::rotationErrorDeg(loop[i].pose, host_[i].pose);
    EXPECT_LT(dMm, 1e-4);
    EXPECT_LT(dDeg, 1e-4);
    maxLoopVsHostMm = std::max(maxLoopVsHostMm, dMm);
    maxLoopVsHostDeg = std::max(maxLoopVsHostDeg, dDeg);
    // Against the truth: the acceptance test's bounds (0.5 mm, 0.1 deg).
    const double eMm = 1e3 * test::positionErrorM(loop[i].pose, truth_[i].pose);
    const double eDeg = test::rotationErrorDeg(loop[i].pose, truth_[i].pose);
    EXPECT_LT(eMm, 0.5);
    EXPECT_LT(eDeg, 0.1);
    maxTruthMm = std::max(maxTruthMm, eMm);
    maxTruthDeg = std::max(maxTruthDeg, eDeg);
    maxHostTruthMm =
        std::max(maxHostTruthMm, 1e3 * test::positionErrorM(host_[i].pose, truth_[i].pose));
    maxHostTruthDeg =
        std::max(maxHostTruthDeg, test::rotationErrorDeg(host_[i].pose, truth_[i].pose));
  }
  EXPECT_GE(found, n - 1) << "the board should be found in (nearly) every frame of the scene";
  std::printf(
      "loop video 1920x1080 GREY: %d frames through vivid's HDMI loop in %.1f s (%d other frames "
      "skipped), board found in %d; loop vs host direct feed max %.2g mm %.2g deg; vs truth max "
      "%.4f mm %.4f deg (host direct feed: %.4f mm %.4f deg)\n",
      n, seconds, otherFrames, found, maxLoopVsHostMm, maxLoopVsHostDeg, maxTruthMm, maxTruthDeg,
      maxHostTruthMm, maxHostTruthDeg);
}

volatile sig_atomic_t gStop = 0;
volatile sig_atomic_t gRestart = 0;
void onSignal(int) { gStop = 1; }
void onRestart(int) { gRestart = 1; }

// Keeps one image on vivid's HDMI output until SIGTERM. vivid's faults reach the output node too:
// a disconnect unplugs every node of the instance (vivid reconnects only once every handle is
// closed, so the node is closed and opened again), a fatal streaming error stops the output
// queue as well, and dropped buffers are kept by the driver. Each of them restarts the output.
int feed(const std::string& path) {
  std::string error;
  test::GrayImage im;
  if (!test::readPgm(path, &im, &error)) {
    std::fprintf(stderr, "feed: %s\n", error.c_str());
    return 1;
  }
  signal(SIGTERM, onSignal);
  signal(SIGINT, onSignal);
  signal(SIGUSR1, onRestart);  // restart the output stream (see daemon_vivid_test.cpp)
  int opens = 0;
  while (!gStop) {
    int rc = 0;
    auto out = test::LoopOutput::open(im.width, im.height, 3, &error, &rc);
    if (!out) {
      if (rc != -ENODEV && rc != -ENOENT && rc != -EBUSY) {
        std::fprintf(stderr, "feed: %s\n", error.c_str());
        return 1;
      }
      usleep(50'000);
      continue;
    }
    out->setImage(im.pixels.data());
    if ((rc = out->start()) < 0) {
      std::fprintf(stderr, "feed: start: %s\n", std::strerror(-rc));
      usleep(50'000);
      continue;
    }
    std::fprintf(stderr, "feed: streaming %s to %s (open %d)\n", path.c_str(), out->path().c_str(),
                 ++opens);
    // vivid's "Percentage of Dropped Buffers" keeps output buffers too: when none has come back
    // for a second, the stream is restarted, which returns them all.
    int64_t lastBack = monotonicUtime();
    while (!gStop && (rc = out->pump()) >= 0) {
      const int64_t now = monotonicUtime();
      if (rc > 0) lastBack = now;
      if (now - lastBack > 1'000'000 || gRestart) break;
      usleep(5'000);
    }
    if (!gStop) {
      std::fprintf(stderr, "feed: output %s, restarting\n",
                   gRestart ? "restart asked for (SIGUSR1)"
                   : rc < 0 ? std::strerror(-rc)
                            : "gave no buffer back for 1 s");
    }
    gRestart = 0;
  }
  return 0;
}

}  // namespace
}  // namespace edgetrack

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--feed") == 0) return edgetrack::feed(argv[2]);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
