// SPDX-License-Identifier: Apache-2.0
// MessageBus over a real LCM instance (udpm://, memq://, file://), and a MessageSource for the
// providers other than udpm:// (see openMessageSource).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "transport/message_bus.h"
#include "transport/message_source.h"

namespace lcm {
class LCM;
}

namespace edgetrack {

class LcmBus final : public MessageBus, public MessageSource {
 public:
  /// Opens LCM at @p url (empty: LCM's default, $LCM_DEFAULT_URL or udpm://239.255.76.67:7667).
  /// @return the bus, or nullptr with a human-readable reason in @p error (if not null) when the
  ///         URL is malformed or LCM fails to initialise (e.g. no route for multicast).
  static std::unique_ptr<LcmBus> create(const std::string& url, std::string* error);

  ~LcmBus() override;

  /// Raw publish: no allocation here (for memq:// LCM itself copies the message).
  /// @return 0, -EINVAL for a null/empty/over-long channel, -EMSGSIZE, or -errno of the send.
  int publish(const char* channel, const uint8_t* data, std::size_t size) override;

  /// Waits up to @p timeoutMs for one incoming message and dispatches it to the subscribers.
  /// @return 1 if a message was handled, 0 on timeout, -errno on failure.
  int handleTimeout(int timeoutMs) override;

  /// File descriptor that becomes readable when handleTimeout(0) would handle a message, for
  /// poll(). Owned by the bus. @return the fd, or -errno.
  int fd() override;

  /// Subscribes @p handler to @p channel (an LCM regular expression, e.g. "EDGETRACK_.*").
  /// Allocates: for set-up time, not the frame path. Subscriptions last as long as the bus.
  /// @return 0 or -errno.
  int subscribeRaw(const std::string& channel, RawHandler handler) override;

  const std::string& url() const { return url_; }

 private:
  struct Subscription;

  LcmBus(std::unique_ptr<lcm::LCM> lcm, std::string url);

  std::unique_ptr<lcm::LCM> lcm_;
  std::string url_;
  std::vector<std::unique_ptr<Subscription>> subscriptions_;
};

}  // namespace edgetrack
