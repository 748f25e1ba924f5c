// SPDX-License-Identifier: Apache-2.0
// Tests of LcmLogReader on hand-made logs: good ones, damaged headers, truncation.
#include "transport/lcm_log_reader.h"

#include <gtest/gtest.h>
#include <unistd.h>
#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace edgetrack {
namespace {

using Bytes = std::vector<uint8_t>;

void putBe(Bytes& b, uint64_t v, int bytes) {
  for (int s = (bytes - 1) * 8; s >= 0; s -= 8) b.push_back(static_cast<uint8_t>(v >> s));
}

// One event as lcm-logger writes it; @p dataLength overrides the header's data length.
Bytes event(int64_t number, const std::string& channel, const Bytes& data,
            int64_t dataLength = -1) {
  Bytes b;
  putBe(b, LcmLogReader::kSyncWord, 4);
  putBe(b, static_cast<uint64_t>(number), 8);
  putBe(b, static_cast<uint64_t>(1'700'000'000'000'000 + number), 8);
  putBe(b, channel.size(), 4);
  putBe(b, static_cast<uint64_t>(dataLength >= 0 ? dataLength : static_cast<int64_t>(data.size())),
        4);
  b.insert(b.end(), channel.begin(), channel.end());
  b.insert(b.end(), data.begin(), data.end());
  return b;
}

class LcmLogReaderTest : public ::testing::Test {
 protected:
  void TearDown() override { std::filesystem::remove(path_); }

  // Writes @p bytes to the log file and reads every event of it.
  void readAll(const Bytes& bytes) {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
    std::string error;
    dut_ = LcmLogReader::open(path_, &error);
    ASSERT_NE(dut_, nullptr) << error;
    LcmLogEvent e;
    int rc = 0;
    while ((rc = dut_->next(&e)) > 0) {
      numbers_.push_back(e.eventNumber);
      channels_.push_back(e.channel);
      data_.emplace_back(e.data, e.data + e.size);
    }
    EXPECT_EQ(rc, 0);
  }

  std::string path_ = (std::filesystem::temp_directory_path() /
                       ("lcm_log_reader_test_" + std::to_string(::getpid()) + ".lcmlog"))
                          .string();
  std::unique_ptr<LcmLogReader> dut_;
  std::vector<int64_t> numbers_;
  std::vector<std::string> channels_;
  std::vector<Bytes> data_;
};

Bytes operator+(Bytes a, const Bytes& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST_F(LcmLogReaderTest, ReadsEveryEventOfAGoodLog) {
  readAll(event(0, "A", {1, 2}) + event(1, "BB", {}) + event(2, "A", Bytes(300, 7)));
  ASSERT_EQ(numbers_.size(), 3u);
  EXPECT_EQ(channels_[1], "BB");
  EXPECT_EQ(data_[0], (Bytes{1, 2}));
  EXPECT_TRUE(data_[1].empty());
  EXPECT_EQ(data_[2].size(), 300u);
  EXPECT_EQ(dut_->stats().badHeaders, 0u);
  EXPECT_FALSE(dut_->stats().truncated);
}

TEST_F(LcmLogReaderTest, ReadsWhatLiblcmWrites) {
  {
    lcm::LogFile log(path_, "w");
    ASSERT_TRUE(log.good());
    uint8_t payload[3] = {9, 8, 7};
    lcm::LogEvent e{};
    e.eventnum = 0;
    e.timestamp = 42;
    e.channel = "EDGETRACK_POSE";
    e.datalen = 3;
    e.data = payload;
    log.writeEvent(&e);
  }
  std::string error;
  dut_ = LcmLogReader::open(path_, &error);
  ASSERT_NE(dut_, nullptr) << error;
  LcmLogEvent e;
  ASSERT_EQ(dut_->next(&e), 1);
  EXPECT_EQ(e.timestampUtime, 42);
  EXPECT_EQ(e.channel, "EDGETRACK_POSE");
  EXPECT_EQ(Bytes(e.data, e.data + e.size), (Bytes{9, 8, 7}));
  EXPECT_EQ(dut_->next(&e), 0);
}

// 106 bytes whose only header claims 0x7FFFFFFF bytes of data: liblcm 1.3.1's reader callocs
// that much and freads into the result unchecked.
TEST_F(LcmLogReaderTest, HugeDataLengthIsABadHeaderNotAnAllocation) {
  const Bytes log = event(0, "EDGETRACK_POSE", Bytes(64, 0), 0x7FFFFFFF);
  ASSERT_EQ(log.size(), 106u);
  readAll(log);
  EXPECT_TRUE(numbers_.empty());
  EXPECT_EQ(dut_->stats().badHeaders, 1u);
  EXPECT_EQ(dut_->stats().bytesSkipped, 106u);
}

TEST_F(LcmLogReaderTest, BadHeaderMidLogIsSkippedToTheNextSyncWord) {
  Bytes bad = event(1, "A", Bytes(10, 1), 0x7FFFFFFF);
  readAll(event(0, "A", {1}) + bad + event(2, "A", {2}) + event(3, "A", {3}));
  EXPECT_EQ(numbers_, (std::vector<int64_t>{0, 2, 3}));
  EXPECT_EQ(dut_->stats().badHeaders, 1u);
  EXPECT_EQ(dut_->stats().bytesSkipped, bad.size());
  EXPECT_FALSE(dut_->stats().truncated);
}

TEST_F(LcmLogReaderTest, GarbageAndBadSyncWordsAreSkipped) {
  Bytes broken = event(1, "A", {5});
  broken[0] = 0x00;  // sync word damaged
  readAll(Bytes{1, 2, 3} + event(0, "A", {1}) + broken + event(2, "A", {2}));
  EXPECT_EQ(numbers_, (std::vector<int64_t>{0, 2}));
  EXPECT_EQ(dut_->stats().badHeaders, 2u);
  EXPECT_EQ(dut_->stats().bytesSkipped, 3u + broken.size());
}

TEST_F(LcmLogReaderTest, NegativeOrZeroLengthsAreBadHeaders) {
  Bytes zeroChannel = event(1, "", {5});
  Bytes negative = event(2, "A", {}, 0xFFFFFFFF);  // -1
  readAll(event(0, "A", {1}) + zeroChannel + negative + event(3, "A", {3}));
  EXPECT_EQ(numbers_, (std::vector<int64_t>{0, 3}));
  EXPECT_EQ(dut_->stats().badHeaders, 2u);
}

TEST_F(LcmLogReaderTest, TruncationMidEventIsReported) {
  const Bytes last = event(1, "A", Bytes(100, 4));
  readAll(event(0, "A", {1}) + Bytes(last.begin(), last.begin() + 60));
  EXPECT_EQ(numbers_, (std::vector<int64_t>{0}));
  EXPECT_TRUE(dut_->stats().truncated);
  EXPECT_EQ(dut_->stats().truncatedBytes, 60u);
  EXPECT_EQ(dut_->stats().badHeaders, 0u);
}

TEST_F(LcmLogReaderTest, TruncationMidHeaderIsReported) {
  const Bytes last = event(1, "A", {});
  readAll(event(0, "A", {1}) + Bytes(last.begin(), last.begin() + 10));
  EXPECT_EQ(numbers_.size(), 1u);
  EXPECT_TRUE(dut_->stats().truncated);
  EXPECT_EQ(dut_->stats().truncatedBytes, 10u);
}

TEST_F(LcmLogReaderTest, EmptyFileHasNoEvents) {
  readAll({});
  EXPECT_TRUE(numbers_.empty());
  EXPECT_EQ(dut_->stats().badHeaders, 0u);
  EXPECT_FALSE(dut_->stats().truncated);
}

TEST(LcmLogReaderOpenTest, MissingFileIsRefused) {
  std::string error;
  EXPECT_EQ(LcmLogReader::open("/nonexistent/x.lcmlog", &error), nullptr);
  EXPECT_NE(error.find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace edgetrack
