// SPDX-License-Identifier: Apache-2.0
// edgetrackd on a real driver, end to end, with faults injected while it runs: vivid's looped
// HDMI input shows a rendered board, a subscriber in the VM watches the status and pose channels.
//
// Runs inside the VM only (tests/vm/run_vm_tests.sh), with /data holding the loop scene
// (capture_loop_frames), edgetrackd and capture_v4l2_loop_test (its --feed mode keeps the board on
// vivid's HDMI output) on PATH, and multicast routed on the VM's loopback. LCM traffic never
// leaves the VM: it has no network but lo.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "capture/v4l2_device.h"
#include "common/clock.h"
#include "edgetrack/lcmt_pose.hpp"
#include "edgetrack/lcmt_status.hpp"
#include "tests/capture/loop_scene.h"
#include "tests/capture/vivid_loop.h"
#include "transport/decode.h"
#include "transport/lcm_bus.h"
#include "transport/status_names.h"

namespace edgetrack {
namespace {

std::string dataDir() {
  const char* d = std::getenv("EDGETRACK_LOOP_DATA");
  return d != nullptr ? d : "/data";
}

pid_t spawn(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    std::fprintf(stderr, "exec %s: %s\n", argv[0], std::strerror(errno));
    _exit(127);
  }
  return pid;
}

// Presses or sets one of vivid's controls through a handle of its own, closed again at once
// (vivid reconnects after a disconnect only when every handle is closed).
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

struct Received {
  int64_t utime = 0;  ///< when it arrived, CLOCK_MONOTONIC (the daemon's clock too: same VM)
  bool isPose = false;
  lcmt_pose pose{};
  lcmt_status status{};
};

const char* name(int8_t state) { return stateName(state); }

class DaemonVividTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    const std::string frame = test::framePath(dataDir(), 0);
    ASSERT_EQ(access(frame.c_str(), R_OK), 0)
        << frame << ": no loop scene (this test runs inside the VM of tests/vm/run_vm_tests.sh)";
    const int input = test::prepareHdmiLoopCapture(1920, 1080, &error);
    ASSERT_GE(input, 0) << error;
    bus_ = LcmBus::create("udpm://239.255.76.67:7667?ttl=0", &error);
    ASSERT_NE(bus_, nullptr) << error << " (is multicast routed on lo?)";
    const auto handler = [this](const char* channel, const uint8_t* data, std::size_t size,
                                int64_t) {
      Received r;
      r.utime = monotonicUtime();
      r.isPose = std::strcmp(channel, "EDGETRACK_POSE") == 0;
      const int rc = r.isPose ? decode(data, size, &r.pose) : decode(data, size, &r.status);
      if (rc < 0) {
        ++malformed_;
        return;
      }
      if (!r.isPose) {
        const lcmt_status& s = r.status;
        std::printf(
            "  status %-12s in state %.1f s, frames %lld errored %lld dropped %lld, "
            "poses %lld, lost %lld reopened %lld failed opens %d errno %d\n",
            name(s.state), s.time_in_state_us / 1e6, static_cast<long long>(s.frames_received),
            static_cast<long long>(s.frames_errored), static_cast<long long>(s.frames_dropped),
            static_cast<long long>(s.poses_published), static_cast<long long>(s.camera_losses),
            static_cast<long long>(s.camera_reopens), s.camera_open_failures, s.camera_last_errno);
      }
      log_.push_back(r);
    };
    ASSERT_EQ(bus_->subscribeRaw("EDGETRACK_POSE", handler), 0);
    ASSERT_EQ(bus_->subscribeRaw("EDGETRACK_STATUS", handler), 0);

    feeder_ = spawn({"capture_v4l2_loop_test", "--feed", frame});
    ASSERT_GT(feeder_, 0);
    const std::string configPath = "/tmp/edgetrackd.toml";
    std::ofstream(configPath) << test::hdmiLoopConfig(
        dataDir() + "/" + test::kCameraFile, input, 1000,
        "[daemon]\nstatus_period_s = 0.2\nlog_level = \"info\"\n");
    daemon_ = spawn({"edgetrackd", "-c", configPath});
    ASSERT_GT(daemon_, 0);
  }

  void TearDown() override {
    for (pid_t* p : {&daemon_, &feeder_}) {
      if (*p > 0) {
        kill(*p, SIGKILL);
        waitpid(*p, nullptr, 0);
        *p = 0;
      }
    }
    vividControl("percentage_of_dropped_buffers", 0);
  }

  // Handles messages until `done` holds or `timeoutS` passes; returns whether it held.
  bool waitUntil(const std::function<bool()>& done, double timeoutS) {
    const int64_t end = monotonicUtime() + static_cast<int64_t>(timeoutS * 1e6);
    while (!done()) {
      if (monotonicUtime() > end) return false;
      bus_->handleTimeout(50);
    }
    return true;
  }
  void handleFor(double seconds) {
    waitUntil([] { return false; }, seconds);
  }
  const lcmt_status* lastStatus() const {
    for (auto it = log_.rbegin(); it != log_.rend(); ++it) {
      if (!it->isPose) return &it->status;
    }
    return nullptr;
  }
  int posesSince(std::size_t from) const {
    int n = 0;
    for (std::size_t i = from; i < log_.size(); ++i) n += log_[i].isPose ? 1 : 0;
    return n;
  }
  // Running, with `n` poses since message `from`.
  bool runningWithPoses(std::size_t from, int n) const {
    const lcmt_status* s = lastStatus();
    return s != nullptr && s->state == lcmt_status::STATE_RUNNING && posesSince(from) >= n;
  }
  // Waits for RUNNING with 3 poses since `from`. vivid (6.1) decides whether the capture shows
  // the output only when one side starts streaming while the other streams; after a fault that
  // restarts both (the daemon's capture, the feeder's output) it was seen, in one run of four, to
  // stay on its own pattern: then the feeder's output is restarted once, and the daemon must
  // publish again without anything done to it.
  bool posesAgain(std::size_t from, const char* after) {
    if (waitUntil([&] { return runningWithPoses(from, 3); }, 15)) return true;
    std::printf(
        "daemon: no poses 15 s after %s (status %s, %lld frames); restarting the "
        "feeder's output to re-establish vivid's loop\n",
        after, lastStatus() ? name(lastStatus()->state) : "none",
        lastStatus() ? static_cast<long long>(lastStatus()->frames_received) : 0LL);
    ++feederRestarts_;
    kill(feeder_, SIGUSR1);
    return waitUntil([&] { return runningWithPoses(from, 3); }, 20);
  }
  bool statusSeen(std::size_t from, const std::function<bool(const lcmt_status&)>& pred) const {
    for (std::size_t i = from; i < log_.size(); ++i) {
      if (!log_[i].isPose && pred(log_[i].status)) return true;
    }
    return false;
  }

  std::unique_ptr<LcmBus> bus_;
  std::vector<Received> log_;
  int malformed_ = 0;
  int feederRestarts_ = 0;
  pid_t daemon_ = 0, feeder_ = 0;
};

TEST_F(DaemonVividTest, FaultsAreReportedNoPoseDuringThemAndItRecovers) {
  // Steady state: the board on the looped input is tracked and published.
  ASSERT_TRUE(waitUntil([&] { return runningWithPoses(0, 5); }, 90))
      << "no RUNNING status with poses within 90 s of starting edgetrackd";
  EXPECT_EQ(lastStatus()->camera_losses, 0);
  EXPECT_EQ(lastStatus()->camera_last_errno, 0);
  std::printf("daemon: streaming, %d poses so far\n", posesSince(0));

  // 1. Unplug (vivid's Disconnect: every node of the instance goes; it comes back when all
  //    handles are closed: the daemon's, the feeder's).
  std::size_t mark = log_.size();
  const int64_t unplugged = monotonicUtime();
  ASSERT_EQ(vividControl("disconnect", 1), 0);
  ASSERT_TRUE(waitUntil(
      [&] {
        return statusSeen(
            mark, [](const lcmt_status& s) { return s.state == lcmt_status::STATE_CAMERA_LOST; });
      },
      10))
      << "no CAMERA_LOST status within 10 s of the disconnect";
  ASSERT_TRUE(waitUntil([&] { return lastStatus()->camera_reopens >= 1; }, 30))
      << "not reopened within 30 s of the disconnect";
  ASSERT_TRUE(posesAgain(mark, "the disconnect")) << "no poses again after the disconnect";
  int64_t lostFrom = 0, lostUntil = 0;
  for (std::size_t i = mark; i < log_.size(); ++i) {
    const Received& r = log_[i];
    if (r.isPose || r.status.state != lcmt_status::STATE_CAMERA_LOST) continue;
    if (lostFrom == 0) lostFrom = r.utime;
    lostUntil = r.utime;
    EXPECT_EQ(r.status.camera_losses, 1);
    EXPECT_EQ(r.status.camera_last_errno, ENODEV);
  }
  for (std::size_t i = mark; i < log_.size(); ++i) {
    const Received& r = log_[i];
    if (!r.isPose) continue;
    // Nothing arrives while the status says the camera is lost, and no pose is of a frame
    // exposed between the unplug and the last CAMERA_LOST status (a stale or repeated one).
    EXPECT_FALSE(r.utime > lostFrom && r.utime < lostUntil) << "pose during CAMERA_LOST";
    EXPECT_FALSE(r.pose.exposure_utime > unplugged + 100'000 && r.pose.exposure_utime < lostUntil)
        << "pose of a frame exposed while the camera was lost";
  }
  EXPECT_EQ(lastStatus()->camera_losses, 1);
  EXPECT_EQ(lastStatus()->camera_reopens, 1);
  EXPECT_EQ(lastStatus()->camera_open_failures, 0);
  std::printf("daemon: disconnect -> CAMERA_LOST for %.1f s -> RUNNING\n",
              (lostUntil - lostFrom) / 1e6);

  // 2. A fatal streaming error (vb2_queue_error): lost, restarted at once, streaming again.
  //    (vivid's REQBUFS / QBUF / STREAMON error injection cannot be aimed at the daemon here: the
  //    feeder restarts its output stream after the same faults and may take the injected error;
  //    the source's handling of them is tested in v4l2_vivid_test.)
  mark = log_.size();
  ASSERT_EQ(vividControl("inject_fatal_streaming_error", 1), 0);
  ASSERT_TRUE(waitUntil([&] { return lastStatus()->camera_reopens >= 2; }, 30))
      << "not reopened within 30 s of the fatal streaming error";
  ASSERT_TRUE(posesAgain(mark, "the fatal streaming error"))
      << "no poses again after the fatal streaming error";
  EXPECT_EQ(lastStatus()->camera_losses, 2);
  EXPECT_EQ(lastStatus()->camera_reopens, 2);
  EXPECT_EQ(lastStatus()->camera_last_errno, EIO);

  // 3. Every buffer dropped: a stalled stream. No frames, so no poses; the daemon restarts the
  //    stream after stall_timeout_ms (1 s) and counts each stall as a loss.
  mark = log_.size();
  const int64_t lossesBefore = lastStatus()->camera_losses;
  const int64_t stalledAt = monotonicUtime();
  ASSERT_EQ(vividControl("percentage_of_dropped_buffers", 100), 0);
  handleFor(3.5);
  const int64_t resumedAt = monotonicUtime();
  const std::size_t resumedMark = log_.size();
  ASSERT_EQ(vividControl("percentage_of_dropped_buffers", 0), 0);
  for (std::size_t i = mark; i < log_.size(); ++i) {
    const Received& r = log_[i];
    if (r.isPose) {
      // Frames already in flight when the control was set may still come, briefly.
      EXPECT_LT(r.pose.exposure_utime, stalledAt + 300'000) << "pose while no frames came";
    }
  }
  EXPECT_GT(lastStatus()->camera_losses, lossesBefore) << "the stall was not noticed";
  EXPECT_EQ(lastStatus()->camera_last_errno, ETIMEDOUT);
  EXPECT_NE(lastStatus()->state, lcmt_status::STATE_RUNNING);
  ASSERT_TRUE(posesAgain(resumedMark, "the stall")) << "no poses again after the stall";
  for (std::size_t i = mark; i < log_.size(); ++i) {
    if (log_[i].isPose && log_[i].pose.exposure_utime > stalledAt + 300'000) {
      EXPECT_GT(log_[i].pose.exposure_utime, resumedAt);
    }
  }

  // 4. Buffers flagged as errors: dropped and counted, nothing else changes. vivid flags the
  //    next buffer either queue completes, the output's or the capture's, so it is pressed until
  //    the capture got one.
  mark = log_.size();
  const int64_t erroredBefore = lastStatus()->frames_errored;
  const int64_t lossesNow = lastStatus()->camera_losses;
  int presses = 0;
  ASSERT_TRUE(waitUntil(
      [&] {
        if (lastStatus()->frames_errored > erroredBefore) return true;
        if (log_.size() > mark + 3 * static_cast<std::size_t>(presses)) {
          ++presses;
          vividControl("inject_v4l2_buf_flag_error", 1);
        }
        return false;
      },
      20))
      << "no error-flagged buffer counted in 20 s (" << presses << " presses)";
  ASSERT_TRUE(waitUntil([&] { return runningWithPoses(mark, 3); }, 10));
  EXPECT_GE(lastStatus()->frames_errored, erroredBefore + 1);
  EXPECT_LE(lastStatus()->frames_errored, erroredBefore + presses);
  EXPECT_EQ(lastStatus()->camera_losses, lossesNow);
  EXPECT_EQ(lastStatus()->state, lcmt_status::STATE_RUNNING);
  std::printf("daemon: %lld error-flagged buffer(s) counted after %d press(es)\n",
              static_cast<long long>(lastStatus()->frames_errored - erroredBefore), presses);

  // Never a repeated frame on the pose channel, never a malformed message.
  int64_t lastSequence = -1;
  for (const Received& r : log_) {
    if (!r.isPose) continue;
    EXPECT_GT(r.pose.sequence, lastSequence);
    lastSequence = r.pose.sequence;
  }
  EXPECT_EQ(malformed_, 0);

  // A clean stop: STOPPING on the status channel, exit status 0.
  mark = log_.size();
  ASSERT_EQ(kill(daemon_, SIGTERM), 0);
  int status = 0;
  ASSERT_TRUE(waitUntil([&] { return waitpid(daemon_, &status, WNOHANG) == daemon_; }, 15));
  daemon_ = 0;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "status " << status;
  handleFor(0.3);
  EXPECT_TRUE(statusSeen(
      mark, [](const lcmt_status& s) { return s.state == lcmt_status::STATE_STOPPING; }));
  std::printf("daemon: %d poses, %zu messages in all, feeder restarted by the test %d time(s)\n",
              posesSince(0), log_.size(), feederRestarts_);
}

}  // namespace
}  // namespace edgetrack
