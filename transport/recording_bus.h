// SPDX-License-Identifier: Apache-2.0
// Test double for MessageBus that keeps a copy of every message published through it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "transport/message_bus.h"

namespace edgetrack {

/// Records (channel, bytes) of each publish. It allocates per call: a test double, never used on
/// the frame path.
class RecordingBus final : public MessageBus {
 public:
  struct Message {
    std::string channel;
    std::vector<uint8_t> data;
  };

  int publish(const char* channel, const uint8_t* data, std::size_t size) override {
    ++calls_;
    if (failWith_ != 0) return failWith_;
    messages_.push_back(Message{std::string(channel), std::vector<uint8_t>(data, data + size)});
    return 0;
  }

  /// Makes every following publish() return @p negativeErrno (0 restores success) without
  /// recording.
  void setFailure(int negativeErrno) { failWith_ = negativeErrno; }

  const std::vector<Message>& messages() const { return messages_; }
  /// Number of publish() calls, including failed ones.
  std::size_t calls() const { return calls_; }
  void clear() {
    messages_.clear();
    calls_ = 0;
  }

 private:
  std::vector<Message> messages_;
  std::size_t calls_ = 0;
  int failWith_ = 0;
};

}  // namespace edgetrack
