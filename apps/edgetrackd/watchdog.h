// SPDX-License-Identifier: Apache-2.0
// Decides when the frame loop pings systemd's watchdog: only on progress, never from a timer.
#pragma once

#include <cstdint>

namespace edgetrack {

/// The frame loop calls onProgress() after every completed iteration (a frame tracked, or a
/// dequeue that timed out and came back). It answers whether to send WATCHDOG=1 now: at most once
/// per quarter of the interval, so consecutive pings are at most about a quarter apart plus one
/// iteration, well inside systemd's "at most half the interval" advice. Because nothing else calls
/// it, a loop stuck inside an iteration (a hung ioctl, a tracker that never returns) stops the
/// pings and systemd kills and restarts the daemon.
///
/// Pure logic on a caller-supplied clock, so tests need no sleeping.
class ProgressWatchdog {
 public:
  /// @param watchdogUsec systemd's WATCHDOG_USEC; 0 disables (onProgress never asks for a ping).
  explicit ProgressWatchdog(uint64_t watchdogUsec);

  bool enabled() const { return periodUsec_ > 0; }
  /// Microseconds between pings while the loop makes progress (a quarter of the interval).
  uint64_t pingPeriodUsec() const { return periodUsec_; }

  /// @param nowUsec CLOCK_MONOTONIC microseconds. Returns true when the caller must ping now
  ///        (the first call always does, so systemd hears from a fresh loop at once).
  bool onProgress(int64_t nowUsec);

 private:
  uint64_t periodUsec_ = 0;
  int64_t lastPingUsec_ = 0;
  bool pinged_ = false;
};

}  // namespace edgetrack
