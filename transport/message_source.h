// SPDX-License-Identifier: Apache-2.0
// The receiving side every subscriber of edgetrack uses: subscribe, wait, dispatch.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace edgetrack {

/// What a receiver refused or dropped before any handler saw it, totals since it was made.
struct ReceiveStats {
  uint64_t datagrams = 0;         ///< datagrams read from the socket
  uint64_t malformed = 0;         ///< datagrams that are not well-formed LCM packets
  uint64_t oversized = 0;         ///< fragmented messages larger than the receiver accepts
  uint64_t fragmentsDropped = 0;  ///< fragments out of order, duplicate or of an abandoned message
  uint64_t reassembled = 0;       ///< fragmented messages completed
  uint64_t messages = 0;          ///< messages handed to a handler
  uint64_t ignored = 0;           ///< well-formed messages on channels nobody subscribed
};

/// A source of received LCM messages. UdpmReceiver (udpm://, datagrams checked by our own code)
/// and LcmBus (any other provider, through liblcm) implement it; openMessageSource picks one.
class MessageSource {
 public:
  /// Called from handleTimeout() on the calling thread for each received message. @p channel and
  /// @p data are borrowed and valid only during the call. @p recvUtime: microseconds,
  /// CLOCK_REALTIME of this host, when the message was received.
  using RawHandler = std::function<void(const char* channel, const uint8_t* data, std::size_t size,
                                        int64_t recvUtime)>;

  virtual ~MessageSource() = default;
  MessageSource(const MessageSource&) = delete;
  MessageSource& operator=(const MessageSource&) = delete;

  /// Subscribes @p handler to @p channel, an LCM regular expression (POSIX extended, matched
  /// against the whole name: "EDGETRACK_.*"). Allocates: for set-up time. Subscriptions last as
  /// long as the source. @return 0 or -errno (-EINVAL for an empty channel or a bad expression).
  virtual int subscribeRaw(const std::string& channel, RawHandler handler) = 0;

  /// Waits up to @p timeoutMs for input and handles what one read brings.
  /// @return 1 if something was read (dispatched, or counted in receiveStats()), 0 on timeout,
  ///         -errno on failure.
  virtual int handleTimeout(int timeoutMs) = 0;

  /// File descriptor that becomes readable when handleTimeout(0) has input, for poll(). Owned by
  /// the source. @return the fd, or -errno.
  virtual int fd() = 0;

  /// What was refused before reaching a handler (all zero where the provider does not tell).
  virtual ReceiveStats receiveStats() const { return {}; }

  /// During a handler's call: the socket that sent the message, its IPv4 address (host order) in
  /// the high 32 bits and UDP port in the low 16; 0 where the provider does not tell. LCM has no
  /// authentication: this tells two publishers apart, it does not say who they are.
  virtual uint64_t currentSender() const { return 0; }

 protected:
  MessageSource() = default;
};

/// The URL an empty one stands for, as liblcm resolves it: $LCM_DEFAULT_URL if set and not
/// empty, else "udpm://239.255.76.67:7667".
std::string resolveLcmUrl(const std::string& url);

/// True if @p url (resolved, see resolveLcmUrl) is a udpm:// URL, which openMessageSource
/// receives without liblcm.
bool isUdpmUrl(const std::string& url);

/// Opens a receiver for @p url (empty: see resolveLcmUrl). udpm:// URLs get a UdpmReceiver, so
/// no datagram from the network ever reaches liblcm's parser; other providers (memq://, file://,
/// tcpq://) get an LcmBus. @return the source, or nullptr with a reason in @p error (if not null).
std::unique_ptr<MessageSource> openMessageSource(const std::string& url, std::string* error);

}  // namespace edgetrack
