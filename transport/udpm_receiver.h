// SPDX-License-Identifier: Apache-2.0
// LCM's UDP multicast (udpm://) received by our own code: every datagram checked, fragments
// reassembled within fixed bounds, so no packet from the network reaches liblcm's parser.
#pragma once

#include <netinet/in.h>
#include <regex.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "transport/message_source.h"

namespace edgetrack {

/// LCM's wire format (lcm_udpm.c), integers big-endian:
///   one datagram:  uint32 magic "LC02", uint32 sequence, channel NUL-terminated, payload
///   a fragment:    uint32 magic "LC03", uint32 message sequence, uint32 payload size,
///                  uint32 offset of this fragment's data, uint16 fragment number,
///                  uint16 fragment count; fragment 0 has the channel NUL-terminated before its
///                  data.
namespace udpm {
inline constexpr uint32_t kMagicShort = 0x4c433032;     // "LC02"
inline constexpr uint32_t kMagicFragment = 0x4c433033;  // "LC03"
inline constexpr std::size_t kShortHeaderSize = 8;
inline constexpr std::size_t kFragmentHeaderSize = 20;
/// liblcm refuses longer channel names (LCM_MAX_CHANNEL_NAME_LENGTH).
inline constexpr std::size_t kMaxChannelLength = 63;
/// The largest UDP payload over IPv4.
inline constexpr std::size_t kMaxDatagramSize = 65507;
}  // namespace udpm

/// Bounds of reassembly. Edgetrack's largest message is a few KiB; liblcm's sender fragments
/// anything above about 1.4 KiB into fragments of at most 1423 bytes.
struct UdpmLimits {
  /// Fragmented messages declaring more bytes are dropped (counted in oversized).
  std::size_t maxMessageSize = 64 * 1024;
  /// Senders whose fragmented message is being reassembled at once; beyond, the oldest is dropped.
  std::size_t maxPartial = 8;
};

/// Turns datagrams into dispatched messages, with no socket: UdpmReceiver feeds it what arrives,
/// tests feed it hand-made packets. Reassembly buffers are allocated in the constructor
/// (maxPartial * maxMessageSize bytes); feed() does not allocate, regexec aside. Not thread-safe.
class UdpmReassembler {
 public:
  /// The most fragments one message may have (a fragment count above is malformed).
  static constexpr std::size_t kMaxFragments = 1024;

  explicit UdpmReassembler(UdpmLimits limits = {});
  ~UdpmReassembler();
  UdpmReassembler(const UdpmReassembler&) = delete;
  UdpmReassembler& operator=(const UdpmReassembler&) = delete;

  /// As MessageSource::subscribeRaw.
  int subscribe(const std::string& channel, MessageSource::RawHandler handler);

  /// Processes one datagram of @p size bytes from sender (@p senderAddress, @p senderPort), both
  /// in network byte order. @p data is borrowed for the call. Whatever is wrong is counted in
  /// stats(), never dispatched.
  void feed(const uint8_t* data, std::size_t size, uint32_t senderAddress, uint16_t senderPort,
            int64_t recvUtime);

  const ReceiveStats& stats() const { return stats_; }
  /// As MessageSource::currentSender.
  uint64_t currentSender() const { return currentSender_; }
  /// What was wrong with the latest refused datagram ("" if none yet); a static string.
  const char* lastProblem() const { return lastProblem_; }

 private:
  struct Subscription {
    regex_t regex;
    MessageSource::RawHandler handler;
  };
  struct Partial {
    bool active = false;
    uint32_t address = 0;
    uint16_t port = 0;
    uint32_t sequence = 0;
    uint32_t size = 0;
    uint16_t count = 0;
    uint16_t received = 0;  // fragments so far, so also the number expected next
    uint64_t bytes = 0;     // data so far, so also the offset expected next
    uint64_t age = 0;       // feed() counter when it started, for dropping the oldest
    char channel[udpm::kMaxChannelLength + 1] = {};
    std::vector<uint8_t> buffer;  // maxMessageSize bytes, allocated once
  };

  void malformed(const char* why);
  void onFragment(const uint8_t* data, std::size_t size, uint32_t address, uint16_t port,
                  int64_t recvUtime);
  bool subscribed(const char* channel) const;
  void dispatch(const char* channel, const uint8_t* data, std::size_t size, int64_t recvUtime);

  UdpmLimits limits_;
  std::vector<std::unique_ptr<Subscription>> subscriptions_;
  std::vector<Partial> partials_;
  uint64_t fed_ = 0;
  uint64_t currentSender_ = 0;
  ReceiveStats stats_;
  const char* lastProblem_ = "";
};

/// Receives one udpm:// group: a socket joined to the group and bound to its address and port,
/// feeding a UdpmReassembler. Owns the socket.
class UdpmReceiver final : public MessageSource {
 public:
  /// Opens @p url, which must be a udpm:// URL (see lcm_url.h; options ttl and recv_buf_size).
  /// @return the receiver, or nullptr with a reason in @p error (if not null).
  static std::unique_ptr<UdpmReceiver> create(const std::string& url, std::string* error,
                                              UdpmLimits limits = {});
  ~UdpmReceiver() override;

  int subscribeRaw(const std::string& channel, RawHandler handler) override;
  /// Reads at most one datagram. @return 1 if one was read, 0 on timeout, -errno.
  int handleTimeout(int timeoutMs) override;
  int fd() override { return fd_; }
  ReceiveStats receiveStats() const override { return reassembler_.stats(); }
  uint64_t currentSender() const override { return reassembler_.currentSender(); }
  const char* lastProblem() const { return reassembler_.lastProblem(); }

 private:
  UdpmReceiver(int fd, UdpmLimits limits);

  int fd_;
  UdpmReassembler reassembler_;
  // One byte more than the largest datagram, so a larger one shows as truncated.
  std::array<uint8_t, udpm::kMaxDatagramSize + 1> buffer_{};
};

}  // namespace edgetrack
