// SPDX-License-Identifier: Apache-2.0
// The one-call interface every publisher writes to, so the daemon can run against a recording fake.
#pragma once

#include <cstddef>
#include <cstdint>

namespace edgetrack {

/// Where encoded messages go (Drake's DrakeLcmInterface, reduced to what the daemon needs).
///
/// Implementations used on the frame path (LcmBus) must not allocate in publish().
class MessageBus {
 public:
  virtual ~MessageBus() = default;

  MessageBus(const MessageBus&) = delete;
  MessageBus& operator=(const MessageBus&) = delete;

  /// Sends @p size bytes at @p data on @p channel (NUL-terminated). Both stay owned by the caller
  /// and are not used after the call returns.
  /// @return 0 on success, -errno on failure.
  virtual int publish(const char* channel, const uint8_t* data, std::size_t size) = 0;

 protected:
  MessageBus() = default;
};

}  // namespace edgetrack
