// SPDX-License-Identifier: Apache-2.0
// Tests of UdpmReassembler with hand-made datagrams (no socket, no network).
#include "transport/udpm_receiver.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace edgetrack {
namespace {

using Bytes = std::vector<uint8_t>;

void put32(Bytes& b, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<uint8_t>(v >> s));
}
void put16(Bytes& b, uint16_t v) {
  b.push_back(static_cast<uint8_t>(v >> 8));
  b.push_back(static_cast<uint8_t>(v));
}

Bytes shortPacket(const std::string& channel, const Bytes& payload, uint32_t sequence = 1) {
  Bytes b;
  put32(b, udpm::kMagicShort);
  put32(b, sequence);
  b.insert(b.end(), channel.begin(), channel.end());
  b.push_back(0);
  b.insert(b.end(), payload.begin(), payload.end());
  return b;
}

Bytes fragment(uint32_t sequence, uint32_t messageSize, uint32_t offset, uint16_t number,
               uint16_t count, const std::string& channel, const Bytes& data) {
  Bytes b;
  put32(b, udpm::kMagicFragment);
  put32(b, sequence);
  put32(b, messageSize);
  put32(b, offset);
  put16(b, number);
  put16(b, count);
  if (number == 0) {
    b.insert(b.end(), channel.begin(), channel.end());
    b.push_back(0);
  }
  b.insert(b.end(), data.begin(), data.end());
  return b;
}

// The payload of @p size bytes whose byte i is i mod 251, so a misplaced byte shows.
Bytes pattern(std::size_t size) {
  Bytes b(size);
  for (std::size_t i = 0; i < size; ++i) b[i] = static_cast<uint8_t>(i % 251);
  return b;
}

class UdpmReassemblerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(dut_.subscribe("EDGETRACK_.*",
                             [this](const char* ch, const uint8_t* d, std::size_t n, int64_t) {
                               channels_.push_back(ch);
                               received_.emplace_back(d, d + n);
                             }),
              0);
  }
  void feed(const Bytes& b, uint32_t sender = 0x0100007f, uint16_t port = 1234) {
    dut_.feed(b.data(), b.size(), sender, port, 0);
  }

  UdpmReassembler dut_{UdpmLimits{4096, 2}};
  std::vector<std::string> channels_;
  std::vector<Bytes> received_;
};

TEST_F(UdpmReassemblerTest, ShortMessageIsDispatched) {
  feed(shortPacket("EDGETRACK_POSE", {1, 2, 3}));
  ASSERT_EQ(received_.size(), 1u);
  EXPECT_EQ(channels_[0], "EDGETRACK_POSE");
  EXPECT_EQ(received_[0], (Bytes{1, 2, 3}));
  EXPECT_EQ(dut_.stats().messages, 1u);
  EXPECT_EQ(dut_.stats().malformed, 0u);
}

TEST_F(UdpmReassemblerTest, OtherChannelIsIgnoredNotMalformed) {
  feed(shortPacket("OTHER", {1}));
  EXPECT_TRUE(received_.empty());
  EXPECT_EQ(dut_.stats().ignored, 1u);
  EXPECT_EQ(dut_.stats().malformed, 0u);
}

TEST_F(UdpmReassemblerTest, SubscriptionIsAnchoredAtBothEnds) {
  feed(shortPacket("X_EDGETRACK_POSE", {1}));
  EXPECT_TRUE(received_.empty());
}

TEST_F(UdpmReassemblerTest, TruncatedHeadersAreMalformed) {
  const Bytes full = fragment(1, 100, 0, 0, 1, "EDGETRACK_POSE", pattern(100));
  for (std::size_t n : {0, 1, 3, 4, 8, 19}) {
    feed(Bytes(full.begin(), full.begin() + static_cast<long>(n)));
  }
  const Bytes s = shortPacket("EDGETRACK_POSE", {});
  feed(Bytes(s.begin(), s.begin() + 9));  // magic, sequence, one byte of channel, no NUL
  EXPECT_TRUE(received_.empty());
  EXPECT_EQ(dut_.stats().malformed, 7u);
}

TEST_F(UdpmReassemblerTest, BadMagicAndBadChannelsAreMalformed) {
  Bytes bad = shortPacket("EDGETRACK_POSE", {1});
  bad[3] = '9';
  feed(bad);
  feed(shortPacket("", {1}));                    // empty channel
  feed(shortPacket(std::string(64, 'E'), {1}));  // longer than LCM allows
  Bytes noNul = shortPacket("EDGETRACK_POSE", {});
  noNul.pop_back();
  feed(noNul);
  EXPECT_TRUE(received_.empty());
  EXPECT_EQ(dut_.stats().malformed, 4u);
}

// The datagram that makes liblcm 1.3.1's receive thread write outside its buffer: 547 bytes, a
// fragment whose offset plus size wraps past 2^32.
TEST_F(UdpmReassemblerTest, FragmentWhoseOffsetWrapsIsMalformed) {
  const std::string channel = "EDGETRACK_POSE";
  const std::size_t dataSize = 547 - udpm::kFragmentHeaderSize - channel.size() - 1;
  const Bytes wrap = fragment(7, 1000, 0xFFFFFF00u, 0, 2, channel, pattern(dataSize));
  ASSERT_EQ(wrap.size(), 547u);
  feed(wrap);
  const Bytes later = fragment(7, 1000, 0xFFFFFF00u, 1, 2, channel, pattern(600));
  feed(later);
  EXPECT_TRUE(received_.empty());
  EXPECT_EQ(dut_.stats().malformed, 2u);
}

TEST_F(UdpmReassemblerTest, FragmentBeyondTheMessageOrBadNumbersIsMalformed) {
  feed(fragment(1, 100, 90, 0, 2, "EDGETRACK_POSE", pattern(20)));  // 90 + 20 > 100
  feed(fragment(1, 100, 0, 2, 2, "EDGETRACK_POSE", pattern(10)));   // number >= count
  feed(fragment(1, 100, 0, 0, 0, "EDGETRACK_POSE", pattern(10)));   // count 0
  feed(fragment(1, 0, 0, 0, 1, "EDGETRACK_POSE", {}));              // empty message
  feed(fragment(1, 100, 0, 0, UdpmReassembler::kMaxFragments + 1, "EDGETRACK_POSE", pattern(10)));
  EXPECT_TRUE(received_.empty());
  EXPECT_EQ(dut_.stats().malformed, 5u);
}

TEST_F(UdpmReassemblerTest, OversizedMessageIsDropped) {
  feed(fragment(1, 4097, 0, 0, 4, "EDGETRACK_POSE", pattern(1000)));
  feed(fragment(1, 4097, 1000, 1, 4, "", pattern(1000)));
  EXPECT_TRUE(received_.empty());
  EXPECT_EQ(dut_.stats().oversized, 1u);
  EXPECT_EQ(dut_.stats().fragmentsDropped, 1u);
}

TEST_F(UdpmReassemblerTest, FragmentedMessageIsReassembled) {
  const Bytes message = pattern(3000);
  const auto part = [&](std::size_t from, std::size_t n) {
    return Bytes(message.begin() + static_cast<long>(from),
                 message.begin() + static_cast<long>(from + n));
  };
  feed(fragment(5, 3000, 0, 0, 3, "EDGETRACK_FUSED", part(0, 1400)));
  feed(fragment(5, 3000, 1400, 1, 3, "", part(1400, 1400)));
  EXPECT_TRUE(received_.empty());
  feed(fragment(5, 3000, 2800, 2, 3, "", part(2800, 200)));
  ASSERT_EQ(received_.size(), 1u);
  EXPECT_EQ(channels_[0], "EDGETRACK_FUSED");
  EXPECT_EQ(received_[0], message);
  EXPECT_EQ(dut_.stats().reassembled, 1u);
  EXPECT_EQ(dut_.stats().malformed, 0u);
}

TEST_F(UdpmReassemblerTest, FragmentBeforeTheFirstIsDroppedAndACopyAfterTheLast) {
  const Bytes message = pattern(2000);
  const Bytes a(message.begin(), message.begin() + 1000);
  const Bytes b(message.begin() + 1000, message.end());
  feed(fragment(9, 2000, 1000, 1, 2, "", b));  // no message being reassembled
  EXPECT_EQ(dut_.stats().fragmentsDropped, 1u);
  feed(fragment(9, 2000, 0, 0, 2, "EDGETRACK_POSE", a));
  feed(fragment(9, 2000, 1000, 1, 2, "", b));
  ASSERT_EQ(received_.size(), 1u);
  EXPECT_EQ(received_[0], message);
  feed(fragment(9, 2000, 1000, 1, 2, "", b));  // a copy after completion belongs to no message
  EXPECT_EQ(received_.size(), 1u);
  EXPECT_EQ(dut_.stats().fragmentsDropped, 2u);
}

TEST_F(UdpmReassemblerTest, DuplicateFragmentAbandonsTheMessage) {
  feed(fragment(3, 3000, 0, 0, 3, "EDGETRACK_POSE", pattern(1000)));
  feed(fragment(3, 3000, 1000, 1, 3, "", pattern(1000)));
  feed(fragment(3, 3000, 1000, 1, 3, "", pattern(1000)));  // duplicate: all three dropped
  EXPECT_EQ(dut_.stats().fragmentsDropped, 3u);
  feed(fragment(3, 3000, 2000, 2, 3, "", pattern(1000)));
  EXPECT_TRUE(received_.empty());
}

TEST_F(UdpmReassemblerTest, ReorderedOrOverlappingFragmentsAreNeverDelivered) {
  feed(fragment(3, 3000, 0, 0, 3, "EDGETRACK_POSE", pattern(1000)));
  feed(fragment(3, 3000, 2000, 2, 3, "", pattern(1000)));  // before fragment 1
  feed(fragment(3, 3000, 1000, 1, 3, "", pattern(1000)));
  EXPECT_TRUE(received_.empty());
  // Three fragments that add up to the size but overlap (0, 1000, 1000) leave a gap.
  feed(fragment(4, 3000, 0, 0, 3, "EDGETRACK_POSE", pattern(1000)));
  feed(fragment(4, 3000, 1000, 1, 3, "", pattern(1000)));
  feed(fragment(4, 3000, 1000, 2, 3, "", pattern(1000)));
  EXPECT_TRUE(received_.empty());
  EXPECT_EQ(dut_.stats().reassembled, 0u);
}

TEST_F(UdpmReassemblerTest, FragmentsShortOfTheSizeAreNotDelivered) {
  feed(fragment(6, 3000, 0, 0, 2, "EDGETRACK_POSE", pattern(1000)));
  feed(fragment(6, 3000, 1000, 1, 2, "", pattern(1000)));  // last, yet 1000 bytes missing
  EXPECT_TRUE(received_.empty());
  EXPECT_EQ(dut_.stats().fragmentsDropped, 2u);
}

TEST_F(UdpmReassemblerTest, FragmentOfAnotherSequenceOrSenderIsDropped) {
  feed(fragment(4, 2000, 0, 0, 2, "EDGETRACK_POSE", pattern(1000)));
  feed(fragment(5, 2000, 1000, 1, 2, "", pattern(1000)));              // other sequence
  feed(fragment(4, 2000, 1000, 1, 2, "", pattern(1000)), 0x0200007f);  // other sender
  EXPECT_TRUE(received_.empty());
  EXPECT_EQ(dut_.stats().fragmentsDropped, 2u);
  feed(fragment(4, 2000, 1000, 1, 2, "", pattern(1000)));
  EXPECT_EQ(received_.size(), 1u);
}

TEST_F(UdpmReassemblerTest, MoreSendersThanSlotsDropTheOldest) {
  for (uint32_t sender = 1; sender <= 3; ++sender) {
    feed(fragment(1, 2000, 0, 0, 2, "EDGETRACK_POSE", pattern(1000)), sender);
  }
  feed(fragment(1, 2000, 1000, 1, 2, "", pattern(1000)), 1);  // its slot went to sender 3
  EXPECT_TRUE(received_.empty());
  feed(fragment(1, 2000, 1000, 1, 2, "", pattern(1000)), 3);
  EXPECT_EQ(received_.size(), 1u);
}

TEST(UdpmReassemblerSubscribeTest, BadRegexIsRefused) {
  UdpmReassembler dut;
  EXPECT_EQ(dut.subscribe("(", [](const char*, const uint8_t*, std::size_t, int64_t) {}), -EINVAL);
  EXPECT_EQ(dut.subscribe("", [](const char*, const uint8_t*, std::size_t, int64_t) {}), -EINVAL);
}

TEST(UdpmReceiverCreateTest, RefusesWhatIsNotUdpm) {
  std::string error;
  EXPECT_EQ(UdpmReceiver::create("memq://", &error), nullptr);
  EXPECT_NE(error, "");
  EXPECT_EQ(UdpmReceiver::create("udpm://10.0.0.1:7667", &error), nullptr);
  EXPECT_NE(error.find("multicast"), std::string::npos);
}

}  // namespace
}  // namespace edgetrack
