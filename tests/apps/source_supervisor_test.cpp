// SPDX-License-Identifier: Apache-2.0
// Tests of SupervisedSource: waiting for a camera, losing it, reopening it with backoff.
#include "apps/common/source_supervisor.h"

#include <cerrno>
#include <deque>

#include <gtest/gtest.h>

#include "edgetrack/lcmt_status.hpp"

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
    f.sequence = nextSequence++;
    return 0;
  }
  void requeue(const FrameView&) override { ++requeues; }
  SourceInfo info() const override { return {}; }
  SourceCounters counters() const override { return {}; }
  const char* describe() const override { return "scripted"; }

 private:
  static int pop(std::deque<int>& q) {
    if (q.empty()) return 0;
    const int rc = q.front();
    q.pop_front();
    return rc;
  }
};

class SupervisedSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto cam = std::make_unique<ScriptedCamera>();
    cam_ = cam.get();
    SupervisorOptions o;
    o.initialBackoffUs = 1000;  // 1 ms: the tests wait for real, briefly
    o.maxBackoffUs = 4000;
    dut_ = std::make_unique<SupervisedSource>(
        std::move(cam), [] { return std::string("why"); }, o);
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
  EXPECT_EQ(dut_->reportedState(lcmt_status::STATE_RUNNING), lcmt_status::STATE_RUNNING);
}

TEST_F(SupervisedSourceTest, AbsentCameraIsWaitedForNotFatal) {
  cam_->startResults = {-ENODEV, -ENODEV, -ENODEV};
  ASSERT_EQ(dut_->start(), 0);
  EXPECT_EQ(dut_->state(), SupervisedSource::State::kWaitingForCamera);
  EXPECT_EQ(dut_->reportedState(lcmt_status::STATE_STARTING),
            lcmt_status::STATE_WAITING_FOR_CAMERA);
  FrameView f;
  EXPECT_EQ(dut_->dequeue(f, 0), -EAGAIN);  // nothing delivered while it is away
  ASSERT_GT(untilFrame(f), 0);
  EXPECT_EQ(cam_->starts, 4);
  EXPECT_EQ(dut_->reopens(), 1u);
  EXPECT_EQ(dut_->reportedState(lcmt_status::STATE_WAITING_FOR_CAMERA),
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
  EXPECT_EQ(dut_->reportedState(lcmt_status::STATE_RUNNING), lcmt_status::STATE_CAMERA_LOST);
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
