// SPDX-License-Identifier: Apache-2.0
// Tests of RecordingBus, the MessageBus fake the daemon's tests publish into.
#include "transport/recording_bus.h"

#include <gtest/gtest.h>

#include <cerrno>

namespace edgetrack {
namespace {

class RecordingBusTest : public ::testing::Test {
 protected:
  RecordingBus dut_;
};

TEST_F(RecordingBusTest, StartsEmpty) {
  EXPECT_TRUE(dut_.messages().empty());
  EXPECT_EQ(dut_.calls(), 0u);
}

TEST_F(RecordingBusTest, RecordsChannelAndBytesInOrder) {
  const uint8_t a[] = {1, 2, 3};
  const uint8_t b[] = {9};
  MessageBus& bus = dut_;
  ASSERT_EQ(bus.publish("A", a, sizeof(a)), 0);
  ASSERT_EQ(bus.publish("B", b, sizeof(b)), 0);
  ASSERT_EQ(dut_.messages().size(), 2u);
  EXPECT_EQ(dut_.messages()[0].channel, "A");
  EXPECT_EQ(dut_.messages()[0].data, (std::vector<uint8_t>{1, 2, 3}));
  EXPECT_EQ(dut_.messages()[1].channel, "B");
  EXPECT_EQ(dut_.messages()[1].data, (std::vector<uint8_t>{9}));
}

TEST_F(RecordingBusTest, InjectedFailureIsReturnedAndNotRecorded) {
  const uint8_t a[] = {1};
  dut_.setFailure(-EAGAIN);
  EXPECT_EQ(dut_.publish("A", a, 1), -EAGAIN);
  EXPECT_TRUE(dut_.messages().empty());
  EXPECT_EQ(dut_.calls(), 1u);
  dut_.setFailure(0);
  EXPECT_EQ(dut_.publish("A", a, 1), 0);
  EXPECT_EQ(dut_.messages().size(), 1u);
}

TEST_F(RecordingBusTest, ClearForgetsEverything) {
  const uint8_t a[] = {1};
  ASSERT_EQ(dut_.publish("A", a, 1), 0);
  dut_.clear();
  EXPECT_TRUE(dut_.messages().empty());
  EXPECT_EQ(dut_.calls(), 0u);
}

}  // namespace
}  // namespace edgetrack
