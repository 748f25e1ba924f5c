// SPDX-License-Identifier: Apache-2.0
// Decides when the frame loop pings systemd's watchdog: only on progress, never from a timer.
#include "apps/edgetrackd/watchdog.h"

namespace edgetrack {

ProgressWatchdog::ProgressWatchdog(uint64_t watchdogUsec) : periodUsec_(watchdogUsec / 4) {
  // A 1-3 us interval would give a period of 0 and disable the watchdog by accident.
  if (watchdogUsec > 0 && periodUsec_ == 0) periodUsec_ = 1;
}

bool ProgressWatchdog::onProgress(int64_t nowUsec) {
  if (periodUsec_ == 0) return false;
  if (pinged_ && nowUsec - lastPingUsec_ < static_cast<int64_t>(periodUsec_)) return false;
  pinged_ = true;
  lastPingUsec_ = nowUsec;
  return true;
}

}  // namespace edgetrack
