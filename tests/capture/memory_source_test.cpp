// SPDX-License-Identifier: Apache-2.0
// Tests of the in-memory frame source.
#include "capture/memory_source.h"

#include <cerrno>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

MemorySource::Image grayImage(int width, int height, int strideBytes, uint8_t value) {
  MemorySource::Image im;
  im.width = width;
  im.height = height;
  im.strideBytes = strideBytes;
  im.pixels.assign(static_cast<std::size_t>(strideBytes) * height, value);
  return im;
}

class MemorySourceTest : public ::testing::Test {
 protected:
  void makeDut(bool loop) {
    MemorySource::Config config;
    config.images.push_back(grayImage(4, 3, 8, 10));
    config.images.push_back(grayImage(4, 3, 8, 20));
    config.images[1].truth.count = 1;
    config.images[1].truth.targets[0].targetId = 7;
    config.loop = loop;
    std::string error;
    dut_ = MemorySource::create(std::move(config), &error);
    ASSERT_NE(dut_, nullptr) << error;
    ASSERT_EQ(dut_->start(), 0);
  }
  std::unique_ptr<MemorySource> dut_;
};

TEST_F(MemorySourceTest, RefusesEmptyImageList) {
  std::string error;
  EXPECT_EQ(MemorySource::create({}, &error), nullptr);
  EXPECT_NE(error.find("no images"), std::string::npos);
}

TEST_F(MemorySourceTest, RefusesStrideSmallerThanRow) {
  MemorySource::Config config;
  config.images.push_back(grayImage(8, 2, 4, 0));
  std::string error;
  EXPECT_EQ(MemorySource::create(std::move(config), &error), nullptr);
  EXPECT_FALSE(error.empty());
}

TEST_F(MemorySourceTest, HandsOutFramesInOrderWithoutCopying) {
  makeDut(false);
  FrameView a;
  ASSERT_EQ(dut_->dequeue(a, 0), 0);
  EXPECT_EQ(a.sequence, 0u);
  EXPECT_EQ(a.data[0], 10);
  EXPECT_EQ(a.strideBytes, 8);
  EXPECT_EQ(a.truth, nullptr);
  dut_->requeue(a);
  FrameView b;
  ASSERT_EQ(dut_->dequeue(b, 0), 0);
  EXPECT_EQ(b.sequence, 1u);
  EXPECT_EQ(b.data[0], 20);
  ASSERT_NE(b.truth, nullptr);
  EXPECT_EQ(b.truth->targets[0].targetId, 7);
  EXPECT_GE(b.exposureUtime, a.exposureUtime);
}

TEST_F(MemorySourceTest, RefusesSecondOutstandingFrame) {
  makeDut(false);
  FrameView a;
  ASSERT_EQ(dut_->dequeue(a, 0), 0);
  FrameView b;
  EXPECT_EQ(dut_->dequeue(b, 0), -EBUSY);
}

TEST_F(MemorySourceTest, EndsWithEpipeUnlessLooping) {
  makeDut(false);
  FrameView f;
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(dut_->dequeue(f, 0), 0);
    dut_->requeue(f);
  }
  EXPECT_EQ(dut_->dequeue(f, 0), -EPIPE);
}

TEST_F(MemorySourceTest, LoopsAndKeepsCountingSequence) {
  makeDut(true);
  FrameView f;
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(dut_->dequeue(f, 0), 0);
    EXPECT_EQ(f.sequence, static_cast<uint64_t>(i));
    EXPECT_EQ(f.data[0], i % 2 == 0 ? 10 : 20);
    dut_->requeue(f);
  }
  EXPECT_EQ(dut_->counters().delivered, 5u);
}

TEST_F(MemorySourceTest, DequeueBeforeStartFails) {
  makeDut(false);
  dut_->stop();
  FrameView f;
  EXPECT_EQ(dut_->dequeue(f, 0), -EPIPE);
}

}  // namespace
}  // namespace edgetrack
