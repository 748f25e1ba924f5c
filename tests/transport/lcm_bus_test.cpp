// SPDX-License-Identifier: Apache-2.0
// Tests of LcmBus over memq:// (in-process, no network); never udpm here.
#include "transport/lcm_bus.h"

#include <gtest/gtest.h>

#include <cerrno>
#include <string>
#include <vector>

namespace edgetrack {
namespace {

struct Received {
  std::string channel;
  std::vector<uint8_t> data;
};

class LcmBusTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    dut_ = LcmBus::create("memq://", &error);
    ASSERT_NE(dut_, nullptr) << error;
  }

  void subscribe(const std::string& channel) {
    ASSERT_EQ(
        dut_->subscribeRaw(channel,
                           [this](const char* ch, const uint8_t* data, std::size_t size, int64_t) {
                             received_.push_back({ch, std::vector<uint8_t>(data, data + size)});
                           }),
        0);
  }

  std::unique_ptr<LcmBus> dut_;
  std::vector<Received> received_;
};

TEST(LcmBusCreateTest, MalformedUrlGivesErrorNotCrash) {
  for (const char* url : {"not a url", "nosuchprovider://x", "://"}) {
    std::string error;
    EXPECT_EQ(LcmBus::create(url, &error), nullptr) << url;
    EXPECT_NE(error.find(url), std::string::npos) << error;
  }
}

TEST(LcmBusCreateTest, NullErrorIsAllowed) { EXPECT_EQ(LcmBus::create("bogus", nullptr), nullptr); }

TEST_F(LcmBusTest, KeepsUrlAndHasFd) {
  EXPECT_EQ(dut_->url(), "memq://");
  EXPECT_GE(dut_->fd(), 0);
}

TEST_F(LcmBusTest, HandleTimeoutWithNothingQueuedTimesOut) {
  subscribe("EDGETRACK_TEST");
  EXPECT_EQ(dut_->handleTimeout(0), 0);
  EXPECT_TRUE(received_.empty());
}

TEST_F(LcmBusTest, RawPublishReachesRawSubscriber) {
  subscribe("EDGETRACK_TEST");
  const uint8_t payload[] = {0xde, 0xad, 0xbe, 0xef, 0x00, 0x01};
  ASSERT_EQ(dut_->publish("EDGETRACK_TEST", payload, sizeof(payload)), 0);
  ASSERT_EQ(dut_->handleTimeout(100), 1);
  ASSERT_EQ(received_.size(), 1u);
  EXPECT_EQ(received_[0].channel, "EDGETRACK_TEST");
  EXPECT_EQ(received_[0].data, std::vector<uint8_t>(payload, payload + sizeof(payload)));
}

TEST_F(LcmBusTest, SubscriptionFiltersChannels) {
  subscribe("EDGETRACK_POSE");
  const uint8_t payload[] = {1};
  ASSERT_EQ(dut_->publish("OTHER", payload, 1), 0);
  ASSERT_EQ(dut_->publish("EDGETRACK_POSE", payload, 1), 0);
  while (dut_->handleTimeout(20) > 0) {
  }
  ASSERT_EQ(received_.size(), 1u);
  EXPECT_EQ(received_[0].channel, "EDGETRACK_POSE");
}

TEST_F(LcmBusTest, RegexSubscriptionSeesAllMatchingChannels) {
  subscribe("EDGETRACK_.*");
  const uint8_t payload[] = {1};
  ASSERT_EQ(dut_->publish("EDGETRACK_POSE", payload, 1), 0);
  ASSERT_EQ(dut_->publish("EDGETRACK_STATUS", payload, 1), 0);
  while (dut_->handleTimeout(20) > 0) {
  }
  ASSERT_EQ(received_.size(), 2u);
  EXPECT_EQ(received_[0].channel, "EDGETRACK_POSE");
  EXPECT_EQ(received_[1].channel, "EDGETRACK_STATUS");
}

TEST_F(LcmBusTest, BadChannelIsRejected) {
  const uint8_t payload[] = {1};
  EXPECT_EQ(dut_->publish(nullptr, payload, 1), -EINVAL);
  EXPECT_EQ(dut_->publish("", payload, 1), -EINVAL);
  EXPECT_EQ(dut_->publish(std::string(64, 'X').c_str(), payload, 1), -EINVAL);
}

TEST_F(LcmBusTest, EmptySubscriptionIsRejected) {
  EXPECT_EQ(dut_->subscribeRaw("", [](const char*, const uint8_t*, std::size_t, int64_t) {}),
            -EINVAL);
  EXPECT_EQ(dut_->subscribeRaw("X", nullptr), -EINVAL);
}

}  // namespace
}  // namespace edgetrack
