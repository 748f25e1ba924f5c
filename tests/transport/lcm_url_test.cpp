// SPDX-License-Identifier: Apache-2.0
// Tests of the LCM URL check: LCM's own grammar accepted, every kind of typo refused with a reason.
#include "transport/lcm_url.h"

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

std::string publishProblem(const char* url) { return lcmUrlProblem(url, LcmUrlUse::kPublish); }

TEST(LcmUrlTest, AcceptsWhatLcmAccepts) {
  for (const char* url :
       {"", "udpm://", "udpm://239.255.76.67:7667?ttl=0", "udpm://239.255.76.67:7667?ttl=1",
        "udpm://239.255.76.67", "udpm://224.0.0.1:1", "udpm://?ttl=1",
        "udpm://239.255.76.67:7667?ttl=1&recv_buf_size=2097152",
        "udpm://239.255.76.67:7667?ttl=1,recv_buf_size=2097152", "memq://", "tcpq://",
        "tcpq://localhost:7700", "tcpq://10.0.0.2", "file:///tmp/a.lcm?mode=w",
        "file:///tmp/a.lcm?mode=a&speed=0.5&start_timestamp=100"}) {
    EXPECT_EQ(publishProblem(url), "") << url;
  }
}

TEST(LcmUrlTest, NoProviderSeparatorIsRefusedWithAnExample) {
  for (const char* url : {"bogus", "udpm:/239.255.76.67", "239.255.76.67:7667"}) {
    const std::string why = publishProblem(url);
    EXPECT_NE(why.find("PROVIDER://"), std::string::npos) << url << ": " << why;
  }
}

TEST(LcmUrlTest, UnknownProviderListsTheKnownOnes) {
  const std::string why = publishProblem("udp://239.255.76.67:7667");
  EXPECT_NE(why.find("unknown LCM provider \"udp\""), std::string::npos) << why;
  EXPECT_NE(why.find("udpm, memq, tcpq, file"), std::string::npos) << why;
}

TEST(LcmUrlTest, UdpmNeedsAMulticastAddress) {
  for (const char* url : {"udpm://10.0.0.1:7667", "udpm://bogus:7667", "udpm://239.1:7667",
                          "udpm://240.0.0.1:7667", "udpm://:7667"}) {
    const std::string why = publishProblem(url);
    EXPECT_NE(why.find("multicast address"), std::string::npos) << url << ": " << why;
  }
}

TEST(LcmUrlTest, PortMustBeOneTo65535) {
  for (const char* url :
       {"udpm://239.255.76.67:", "udpm://239.255.76.67:0", "udpm://239.255.76.67:99999",
        "udpm://239.255.76.67:12ab", "udpm://239.255.76.67:7667:3", "tcpq://localhost:abc"}) {
    const std::string why = publishProblem(url);
    EXPECT_NE(why.find("1..65535"), std::string::npos) << url << ": " << why;
  }
}

TEST(LcmUrlTest, UdpmOptionsAreChecked) {
  EXPECT_NE(publishProblem("udpm://239.255.76.67:7667?ttl=abc").find("ttl must be"),
            std::string::npos);
  EXPECT_NE(publishProblem("udpm://239.255.76.67:7667?ttl=300").find("0..255"), std::string::npos);
  EXPECT_NE(publishProblem("udpm://239.255.76.67:7667?recv_buf_size=x").find("recv_buf_size"),
            std::string::npos);
  const std::string unknown = publishProblem("udpm://239.255.76.67:7667?tll=1");
  EXPECT_NE(unknown.find("unknown udpm option \"tll\""), std::string::npos) << unknown;
  EXPECT_NE(publishProblem("udpm://239.255.76.67:7667?ttl").find("KEY=VALUE"), std::string::npos);
  EXPECT_NE(publishProblem("udpm://239.255.76.67:7667?ttl=0&ttl=1").find("twice"),
            std::string::npos);
}

TEST(LcmUrlTest, MemqAndTcpqTakeNoOptions) {
  EXPECT_NE(publishProblem("memq://x"), "");
  EXPECT_NE(publishProblem("memq://?a=b"), "");
  EXPECT_NE(publishProblem("tcpq://localhost:7700?x=1").find("no options"), std::string::npos);
}

TEST(LcmUrlTest, FileNeedsANameAndAWritingModeToPublish) {
  EXPECT_NE(publishProblem("file://").find("file name"), std::string::npos);
  EXPECT_NE(publishProblem("file:///tmp/a.lcm?mode=q").find("r, w or a"), std::string::npos);
  EXPECT_NE(publishProblem("file:///tmp/a.lcm?speed=fast&mode=w").find("speed"), std::string::npos);
  EXPECT_NE(publishProblem("file:///tmp/a.lcm?mode=w&colour=red").find("unknown file option"),
            std::string::npos);
  // LCM opens a file for reading unless told otherwise: fine to subscribe to, not to publish on.
  EXPECT_NE(publishProblem("file:///tmp/a.lcm").find("mode=w"), std::string::npos);
  EXPECT_EQ(lcmUrlProblem("file:///tmp/a.lcm", LcmUrlUse::kSubscribe), "");
}

TEST(LcmUrlTest, TheReasonQuotesTheUrl) {
  EXPECT_EQ(publishProblem("udpm://239.255.76.67:7667?ttl=1x")
                .rfind("\"udpm://239.255.76.67:7667?ttl=1x\": ", 0),
            0u);
}

}  // namespace
}  // namespace edgetrack
