// SPDX-License-Identifier: Apache-2.0
// Tests of SupervisedSource: waiting for a camera, losing it, reopening it with backoff.
#include "capture/supervised_source.h"

#include <unistd.h>

#include <cerrno>
#include <deque>

#include <gtest/gtest.h>

#include "common/clock.h"
#include "edgetrack/lcmt_status.hpp"
#include "pipeline/pipeline.h"
#include "transport/recording_bus.h"

namespace edgetrack {
namespace {

// A camera whose start() and dequeue() results are scripted; it counts what was asked of it.
class ScriptedCamera final : public FrameSource {
 public:
  std::deque<int> startResults;    // popped per start(); empty: 0
  std::deque<int> dequeueResults;  // popped per dequeue(); empty: a frame
  int starts = 0, stops = 0, requeues = 0;
  uint64_t nextSequence = 0;
  bool streaming = false;
  uint8_t pixel = 0;

  int start() override {
    ++starts;
    const int rc = pop(startResults);
    streaming = rc == 0;
    if (streaming) nextSequence = 0;  // like a driver: counts from 0 after every start
    return rc;
  }
  void stop() override {
    ++stops;
    streaming = false;
  }
  int dequeue(FrameView& f, int) override {
    EXPECT_TRUE(streaming) << "dequeue on a camera that is not streaming";
    const int rc = pop(dequeueResults);
    if (rc != 0) return rc;
    f = FrameView{};
    f.data = &pixel;
    f.width = f.height = f.strideBytes = 1;
    f.sizeBytes = 1;
    f.sequence = nextSequence++;
    return 0;
  }
  void requeue(const FrameView&) override { ++requeues; }
  SourceInfo info() const override { return {}; }
  SourceCounters counters() const override { return {}; }
  const char* describe() const override { return "scripted"; }
  const char* lastError() const override { return "why"; }

 private:
  static int pop(std::deque<int>& q) {
    if (q.empty()) return 0;
    const int rc = q.front();
    q.pop_front();
    return rc;
  }
};

// A target that is never in view: the pipeline tests below are about the status, not poses.
class NeverFound final : public TargetTracker {
 public:
  uint16_t id() const override { return 1; }
  TargetKind kind() const override { return TargetKind::kCheckerboard; }
  void process(const cv::Mat&, const CameraModel&, TargetObservation& out) override {
    out = TargetObservation{};
    out.targetId = 1;
  }
  void reset() override {}
};

class SupervisedSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto cam = std::make_unique<ScriptedCamera>();
    cam_ = cam.get();
    SupervisorOptions o;
    o.initialBackoffUs = 1000;  // 1 ms: the tests wait for real, briefly
    o.maxBackoffUs = 4000;
    dut_ = std::make_unique<SupervisedSource>(std::move(cam), o);
  }
  // Calls dequeue until a frame comes (at most `tries` calls); returns the calls it took.
  int untilFrame(FrameView& f, int tries = 200) {
    for (int i = 1; i <= tries; ++i) {
      if (dut_->dequeue(f, 2) == 0) return i;
    }
    return -1;
  }
  ScriptedCamera* cam_ = nullptr;
  std::unique_ptr<SupervisedSource> dut_;
};

TEST_F(SupervisedSourceTest, StreamsWhenTheCameraIsThere) {
  ASSERT_EQ(dut_->start(), 0);
  EXPECT_EQ(dut_->state(), SupervisedSource::State::kStreaming);
  FrameView f;
  ASSERT_EQ(dut_->dequeue(f, 10), 0);
  dut_->requeue(f);
  EXPECT_EQ(cam_->requeues, 1);
  EXPECT_EQ(reportedState(dut_->counters(), lcmt_status::STATE_RUNNING),
            lcmt_status::STATE_RUNNING);
}

TEST_F(SupervisedSourceTest, AbsentCameraIsWaitedForNotFatal) {
  cam_->startResults = {-ENODEV, -ENODEV, -ENODEV};
  ASSERT_EQ(dut_->start(), 0);
  EXPECT_EQ(dut_->state(), SupervisedSource::State::kWaitingForCamera);
  EXPECT_EQ(reportedState(dut_->counters(), lcmt_status::STATE_STARTING),
            lcmt_status::STATE_WAITING_FOR_CAMERA);
  FrameView f;
  EXPECT_EQ(dut_->dequeue(f, 0), -EAGAIN);  // nothing delivered while it is away
  ASSERT_GT(untilFrame(f), 0);
  EXPECT_EQ(cam_->starts, 4);
  EXPECT_EQ(dut_->reopens(), 1u);
  EXPECT_EQ(reportedState(dut_->counters(), lcmt_status::STATE_WAITING_FOR_CAMERA),
            lcmt_status::STATE_STARTING);
}

TEST_F(SupervisedSourceTest, ConfigurationErrorAtFirstStartIsReturned) {
  cam_->startResults = {-EINVAL};
  EXPECT_EQ(dut_->start(), -EINVAL);
}

TEST_F(SupervisedSourceTest, UnplugIsCameraLostThenReopenedWithSequenceContinuing) {
  ASSERT_EQ(dut_->start(), 0);
  FrameView f;
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(dut_->dequeue(f, 10), 0);
    dut_->requeue(f);
  }
  EXPECT_EQ(f.sequence, 2u);
  cam_->dequeueResults = {-ENODEV};
  cam_->startResults = {-ENODEV, -ENOENT};
  EXPECT_EQ(dut_->dequeue(f, 10), -EAGAIN);
  EXPECT_EQ(dut_->state(), SupervisedSource::State::kCameraLost);
  EXPECT_EQ(reportedState(dut_->counters(), lcmt_status::STATE_RUNNING),
            lcmt_status::STATE_CAMERA_LOST);
  EXPECT_EQ(cam_->stops, 1);
  EXPECT_EQ(dut_->losses(), 1u);
  ASSERT_GT(untilFrame(f), 0);
  EXPECT_EQ(cam_->starts, 4);  // the first, two failures, the reopen
  EXPECT_EQ(f.sequence, 3u);   // the camera counted from 0 again; the numbers carry on
  dut_->requeue(f);
}

TEST_F(SupervisedSourceTest, StallAndFatalErrorRestartAtOnce) {
  for (const int fault : {-ETIMEDOUT, -EIO}) {
    ASSERT_EQ(dut_->start(), 0);
    cam_->dequeueResults = {fault};
    FrameView f;
    EXPECT_EQ(dut_->dequeue(f, 10), -EAGAIN);
    EXPECT_EQ(dut_->state(), SupervisedSource::State::kCameraLost);
    const int startsBefore = cam_->starts;
    EXPECT_EQ(dut_->dequeue(f, 10), -EAGAIN);  // this call restarts it, without a backoff wait
    EXPECT_EQ(cam_->starts, startsBefore + 1);
    EXPECT_EQ(dut_->state(), SupervisedSource::State::kStreaming);
    EXPECT_EQ(dut_->dequeue(f, 10), 0);
    dut_->requeue(f);
  }
}

TEST_F(SupervisedSourceTest, BackoffDoublesUpToTheMaximumAndResetsOnSuccess) {
  cam_->startResults = {-ENODEV, -ENODEV, -ENODEV, -ENODEV};
  ASSERT_EQ(dut_->start(), 0);
  EXPECT_EQ(dut_->currentBackoffUs(), 2000);
  FrameView f;
  std::vector<int64_t> seen{dut_->currentBackoffUs()};
  while (cam_->starts < 5) {
    dut_->dequeue(f, 5);
    if (seen.back() != dut_->currentBackoffUs()) seen.push_back(dut_->currentBackoffUs());
  }
  EXPECT_EQ(seen, (std::vector<int64_t>{2000, 4000, 1000}));
}

TEST_F(SupervisedSourceTest, CountersSayHowOftenWhyAndWhenTheNextTryIs) {
  ASSERT_EQ(dut_->start(), 0);
  EXPECT_EQ(dut_->lastErrno(), 0);
  EXPECT_EQ(dut_->retryInUs(0), 0);
  FrameView f;
  cam_->dequeueResults = {-ENODEV};
  cam_->startResults = {-ENODEV, -ENOENT};
  const int64_t before = monotonicUtime();
  EXPECT_EQ(dut_->dequeue(f, 0), -EAGAIN);
  const int64_t after = monotonicUtime();
  EXPECT_EQ(dut_->losses(), 1u);
  EXPECT_EQ(dut_->lastErrno(), ENODEV);
  EXPECT_EQ(dut_->openFailures(), 0);
  // Unplugged: the first reopen waits one backoff period (1 ms) from the loss.
  EXPECT_GE(dut_->retryInUs(before), 1000);
  EXPECT_LE(dut_->retryInUs(after), 1000);
  while (cam_->starts < 3) dut_->dequeue(f, 2);  // the two failed opens
  EXPECT_EQ(dut_->openFailures(), 2);
  EXPECT_EQ(dut_->lastErrno(), ENOENT);
  EXPECT_EQ(dut_->reopens(), 0u);
  ASSERT_GT(untilFrame(f), 0);
  dut_->requeue(f);
  EXPECT_EQ(dut_->reopens(), 1u);
  EXPECT_EQ(dut_->openFailures(), 0);
  EXPECT_EQ(dut_->lastErrno(), ENOENT);  // the cause stays visible after the recovery
  EXPECT_EQ(dut_->retryInUs(monotonicUtime()), 0);
  // A second loss counts again.
  cam_->dequeueResults = {-EIO};
  EXPECT_EQ(dut_->dequeue(f, 0), -EAGAIN);
  EXPECT_EQ(dut_->losses(), 2u);
  EXPECT_EQ(dut_->lastErrno(), EIO);
  EXPECT_EQ(dut_->retryInUs(monotonicUtime()), 0);  // a fatal error is retried at once
}

// What an operator sees in lcm-spy: the pipeline copies the supervisor's counters into the status
// and says how long it has been in its state.
TEST_F(SupervisedSourceTest, PipelineStatusCarriesTheCameraCounters) {
  CameraModel camera = CameraModel::fromVerticalFov(1, 1, 60);
  std::string error;
  std::vector<std::unique_ptr<TargetTracker>> targets;
  targets.push_back(std::make_unique<NeverFound>());
  auto tracker = Tracker::create(camera, std::move(targets), &error);
  ASSERT_NE(tracker, nullptr) << error;
  // Backoffs long enough that "the next try is in the future" holds while the test looks.
  auto cam = std::make_unique<ScriptedCamera>();
  cam_ = cam.get();
  SupervisorOptions o;
  o.initialBackoffUs = 100'000;
  o.maxBackoffUs = 200'000;
  dut_ = std::make_unique<SupervisedSource>(std::move(cam), o);
  RecordingBus bus;
  Publisher publisher(bus, PublisherChannels{}, 0);
  Pipeline pipeline(*dut_, *tracker, publisher, PipelineOptions{});
  auto lastStatus = [&bus] {
    lcmt_status s{};
    for (const auto& m : bus.messages()) {
      if (m.channel != "EDGETRACK_STATUS") continue;
      EXPECT_GE(s.decode(m.data.data(), 0, static_cast<int>(m.data.size())), 0);
    }
    return s;
  };
  ASSERT_EQ(dut_->start(), 0);
  ASSERT_EQ(pipeline.step(0), 0);
  pipeline.setState(reportedState(dut_->counters(), pipeline.state()));
  EXPECT_EQ(pipeline.state(), lcmt_status::STATE_RUNNING);

  cam_->dequeueResults = {-ENODEV};
  cam_->startResults = {-ENODEV};
  const int64_t beforeLoss = monotonicUtime();
  EXPECT_EQ(pipeline.step(0), -EAGAIN);
  pipeline.setState(reportedState(dut_->counters(), pipeline.state()));
  const int64_t lostAt = monotonicUtime();
  usleep(2000);
  pipeline.publishStatusIfDue(monotonicUtime(), true);
  lcmt_status s = lastStatus();
  EXPECT_EQ(s.state, lcmt_status::STATE_CAMERA_LOST);
  EXPECT_EQ(s.camera_losses, 1);
  EXPECT_EQ(s.camera_reopens, 0);
  EXPECT_EQ(s.camera_last_errno, ENODEV);
  EXPECT_GE(s.time_in_state_us, s.utime - lostAt);
  EXPECT_LE(s.time_in_state_us, s.utime - beforeLoss);
  EXPECT_LE(s.camera_retry_in_us, 100'000);

  while (cam_->starts < 2) pipeline.step(2);  // one failed open
  pipeline.publishStatusIfDue(monotonicUtime(), true);
  s = lastStatus();
  EXPECT_EQ(s.camera_open_failures, 1);
  EXPECT_GT(s.camera_retry_in_us, 0);  // the second try, 0.2 s after the first
  EXPECT_LE(s.camera_retry_in_us, 200'000);

  for (int i = 0; i < 1000 && pipeline.framesProcessed() < 2; ++i) {
    pipeline.step(2);
    pipeline.setState(reportedState(dut_->counters(), pipeline.state()));
  }
  ASSERT_EQ(pipeline.framesProcessed(), 2u);
  pipeline.publishStatusIfDue(monotonicUtime(), true);
  s = lastStatus();
  EXPECT_EQ(s.state, lcmt_status::STATE_RUNNING);
  EXPECT_EQ(s.camera_losses, 1);
  EXPECT_EQ(s.camera_reopens, 1);
  EXPECT_EQ(s.camera_open_failures, 0);
  EXPECT_EQ(s.camera_retry_in_us, 0);
  EXPECT_LT(s.time_in_state_us, s.utime - lostAt);  // a new state, a new clock
}

TEST_F(SupervisedSourceTest, OtherErrorsPassThrough) {
  ASSERT_EQ(dut_->start(), 0);
  cam_->dequeueResults = {-EAGAIN, -EPIPE};
  FrameView f;
  EXPECT_EQ(dut_->dequeue(f, 1), -EAGAIN);
  EXPECT_EQ(dut_->dequeue(f, 1), -EPIPE);
  EXPECT_EQ(dut_->state(), SupervisedSource::State::kStreaming);
  dut_->stop();
  EXPECT_EQ(dut_->dequeue(f, 1), -EPIPE);
}

}  // namespace
}  // namespace edgetrack
