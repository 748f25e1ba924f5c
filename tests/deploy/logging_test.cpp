// SPDX-License-Identifier: Apache-2.0
// Tests of the daemon's log format: sd-daemon priority prefixes for journald, levels otherwise.
#include "apps/edgetrackd/logging.h"

#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace edgetrack {
namespace {

std::string formatted(spdlog::formatter& f, spdlog::level::level_enum level, const char* text) {
  spdlog::details::log_msg msg("edgetrackd", level, text);
  spdlog::memory_buf_t buf;
  f.format(msg, buf);
  return fmt::to_string(buf);
}

TEST(LoggingTest, PrioritiesFollowSyslog) {
  EXPECT_EQ(syslogPriority(spdlog::level::trace), 7);
  EXPECT_EQ(syslogPriority(spdlog::level::debug), 7);
  EXPECT_EQ(syslogPriority(spdlog::level::info), 6);
  EXPECT_EQ(syslogPriority(spdlog::level::warn), 4);
  EXPECT_EQ(syslogPriority(spdlog::level::err), 3);
  EXPECT_EQ(syslogPriority(spdlog::level::critical), 2);
}

TEST(LoggingTest, JournalLinesStartWithThePriority) {
  auto dut_ = makeDaemonFormatter(true);
  EXPECT_EQ(formatted(*dut_, spdlog::level::err, "LCM: no route"), "<3>LCM: no route\n");
  EXPECT_EQ(formatted(*dut_, spdlog::level::warn, "slow"), "<4>slow\n");
  EXPECT_EQ(formatted(*dut_, spdlog::level::info, "running"), "<6>running\n");
}

TEST(LoggingTest, TerminalLinesNameTheLevel) {
  auto dut_ = makeDaemonFormatter(false);
  const std::string line = formatted(*dut_, spdlog::level::err, "boom");
  EXPECT_NE(line.find("error"), std::string::npos);
  EXPECT_NE(line.find("boom"), std::string::npos);
  EXPECT_NE(line.rfind("<", 0), 0u);
}

TEST(LoggingTest, JournalStreamMustMatchStderr) {
  struct stat st {};
  ASSERT_EQ(fstat(STDERR_FILENO, &st), 0);
  unsetenv("JOURNAL_STREAM");
  EXPECT_FALSE(stderrIsJournal());
  setenv("JOURNAL_STREAM", fmt::format("{}:{}", st.st_dev, st.st_ino).c_str(), 1);
  EXPECT_TRUE(stderrIsJournal());
  // Another stream's identity (stderr redirected under a service) is not journald's.
  setenv("JOURNAL_STREAM", fmt::format("{}:{}", st.st_dev, st.st_ino + 1).c_str(), 1);
  EXPECT_FALSE(stderrIsJournal());
  setenv("JOURNAL_STREAM", "garbage", 1);
  EXPECT_FALSE(stderrIsJournal());
  unsetenv("JOURNAL_STREAM");
}

}  // namespace
}  // namespace edgetrack
