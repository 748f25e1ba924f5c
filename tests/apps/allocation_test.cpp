// SPDX-License-Identifier: Apache-2.0
// The steady tracking state allocates nothing: dequeue, track, encode, publish, requeue.
//
// malloc and operator new are interposed in this binary (common/alloc_counter.h) and count
// calls made on the frame-loop thread. 1,000 frames after warm-up must make exactly zero.
#include <malloc.h>

#include <cmath>
#include <cstdlib>

#include <gtest/gtest.h>

#include "apps/common/bench_frames.h"
#include "capture/memory_source.h"
#include "common/alloc_counter.h"
#include "common/clock.h"
#include "pipeline/pipeline.h"
#include "tracker/checkerboard_tracker.h"
#include "transport/lcm_bus.h"

namespace edgetrack {
namespace {

constexpr int kPathFrames = 24;

// Accepts every message and keeps nothing: the publisher's own encode path, without a network.
class NullBus final : public MessageBus {
 public:
  int publish(const char*, const uint8_t*, std::size_t) override {
    ++messages;
    return 0;
  }
  long messages = 0;
};

class AllocationTest : public ::testing::Test {
 protected:
  void SetUp() override {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "the sanitizer's allocator replaces malloc; this test needs its own";
#endif
    // The daemon's heap settings (common/heap.h).
    mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
    MemorySource::Config sc;
    std::string error;
    sc.images = renderBoardLoop(kPathFrames, &error);
    ASSERT_FALSE(sc.images.empty()) << error;
    sc.loop = true;
    source_ = MemorySource::create(std::move(sc), &error);
    ASSERT_NE(source_, nullptr) << error;
    ASSERT_EQ(source_->start(), 0);
    std::vector<std::unique_ptr<TargetTracker>> targets;
    targets.push_back(CheckerboardTracker::create(1, BoardSpec{9, 6, 0.005}, {}, &error));
    ASSERT_NE(targets.back(), nullptr) << error;
    tracker_ =
        Tracker::create(CameraModel::fromVerticalFov(1920, 1080, 60), std::move(targets), &error);
    ASSERT_NE(tracker_, nullptr) << error;
  }

  // Runs warm-up frames, then `frames` counted ones; returns the allocations counted.
  long run(MessageBus& bus, int frames) {
    Publisher publisher(bus, PublisherChannels{}, 0);
    PipelineOptions options;
    options.statusPeriodUs = 20000;  // several status messages inside the counted frames
    Pipeline dut_(*source_, *tracker_, publisher, options);
    for (int i = 0; i < 2 * kPathFrames; ++i) {
      EXPECT_EQ(dut_.step(0), 0);
      dut_.publishStatusIfDue(monotonicUtime());
    }
    const uint64_t before = dut_.posesPublished();
    AllocationCounter::start();
    for (int i = 0; i < frames; ++i) {
      dut_.step(0);
      dut_.publishStatusIfDue(monotonicUtime());
    }
    const long allocations = AllocationCounter::stop();
    published_ = dut_.posesPublished() - before;
    return allocations;
  }

  std::unique_ptr<MemorySource> source_;
  std::unique_ptr<Tracker> tracker_;
  uint64_t published_ = 0;
};

TEST_F(AllocationTest, CountsAnAllocationWhenThereIsOne) {
  // The counter itself must work, or a zero below would prove nothing.
  AllocationCounter::start();
  void* volatile p = std::malloc(16);
  auto* volatile q = new int(3);
  const long counted = AllocationCounter::stop();
  std::free(p);
  delete q;
  EXPECT_EQ(counted, 2);
}

TEST_F(AllocationTest, ThousandTrackedFramesAllocateNothing) {
  NullBus bus;
  EXPECT_EQ(run(bus, 1000), 0);
  EXPECT_EQ(published_, 1000u) << "every frame must be tracked and published";
}

TEST_F(AllocationTest, ThousandFramesOverRealLcmAllocateNothing) {
  if (std::getenv("EDGETRACK_NETNS") == nullptr) {
    GTEST_FAIL() << "needs a private network namespace: run through tools/netns-run.sh";
  }
  std::string error;
  auto bus = LcmBus::create("udpm://239.255.76.67:7667?ttl=0", &error);
  ASSERT_NE(bus, nullptr) << error;
  EXPECT_EQ(run(*bus, 1000), 0);
  EXPECT_EQ(published_, 1000u);
}

}  // namespace
}  // namespace edgetrack
