// SPDX-License-Identifier: Apache-2.0
// Tests of SystemdNotifier: the exact datagrams it sends to $NOTIFY_SOCKET.
#include "apps/edgetrackd/notifier.h"

#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace edgetrack {
namespace {

class NotifierTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = fmt::format("/tmp/edgetrack-notifier-test-{}.sock", getpid());
    unlink(path_.c_str());
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    ASSERT_GE(fd_, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", path_.c_str());
    ASSERT_EQ(bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
    timeval tv{2, 0};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
    setenv("NOTIFY_SOCKET", path_.c_str(), 1);
    setenv("WATCHDOG_USEC", "3000000", 1);
    unsetenv("WATCHDOG_PID");
  }
  void TearDown() override {
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    if (fd_ >= 0) close(fd_);
    unlink(path_.c_str());
  }
  std::string receive() {
    char buf[4096];
    const ssize_t n = recv(fd_, buf, sizeof(buf), 0);
    return n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string("<nothing>");
  }
  std::string path_;
  int fd_ = -1;
};

TEST_F(NotifierTest, DisabledWithoutSocketSendsNothing) {
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  SystemdNotifier dut_;
  EXPECT_FALSE(dut_.enabled());
  EXPECT_EQ(dut_.watchdogUsec(), 0u);
  EXPECT_EQ(dut_.ready("x"), 0);
}

TEST_F(NotifierTest, ReadsTheWatchdogInterval) {
  SystemdNotifier dut_;
  EXPECT_TRUE(dut_.enabled());
  EXPECT_EQ(dut_.watchdogUsec(), 3000000u);
}

TEST_F(NotifierTest, WatchdogOfAnotherProcessIsIgnored) {
  setenv("WATCHDOG_PID", "1", 1);
  SystemdNotifier dut_;
  EXPECT_EQ(dut_.watchdogUsec(), 0u);
}

TEST_F(NotifierTest, SendsTheProtocolMessages) {
  SystemdNotifier dut_;
  ASSERT_EQ(dut_.ready("RUNNING: 30 frames/s"), 0);
  EXPECT_EQ(receive(), "READY=1\nSTATUS=RUNNING: 30 frames/s");
  ASSERT_EQ(dut_.status("RUNNING"), 0);
  EXPECT_EQ(receive(), "STATUS=RUNNING");
  ASSERT_EQ(dut_.reloading(123456789), 0);
  EXPECT_EQ(receive(), "RELOADING=1\nMONOTONIC_USEC=123456789\nSTATUS=reloading the configuration");
  ASSERT_EQ(dut_.watchdogPing(), 0);
  EXPECT_EQ(receive(), "WATCHDOG=1");
  ASSERT_EQ(dut_.stopping("stopping"), 0);
  EXPECT_EQ(receive(), "STOPPING=1\nSTATUS=stopping");
}

TEST_F(NotifierTest, AMissingSocketIsAnError) {
  setenv("NOTIFY_SOCKET", "/nonexistent/edgetrack.sock", 1);
  SystemdNotifier dut_;
  EXPECT_LT(dut_.ready("x"), 0);
}

}  // namespace
}  // namespace edgetrack
