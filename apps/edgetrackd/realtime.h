// SPDX-License-Identifier: Apache-2.0
// Optional real-time settings of the daemon: CPU affinity, SCHED_FIFO priority, memory locking.
#pragma once

#include <string>
#include <vector>

#include "apps/common/config.h"

namespace edgetrack {

/// What happened to one setting.
struct RealtimeOutcome {
  std::string setting;  ///< the config key, e.g. "daemon.sched_priority"
  int rc = 0;           ///< 0 applied, -errno refused by the kernel
  std::string message;  ///< one line for the log: what was applied, or why not and how to grant it
};

/// Applies the [daemon] real-time keys to the calling process (call from the frame-loop thread
/// before it starts, so threads created later inherit them). Settings left at their defaults are
/// not touched. A setting the kernel refuses for lack of permission (EPERM: no LimitRTPRIO=,
/// RestrictRealtime=yes, no LimitMEMLOCK=) is reported and skipped: the daemon still runs, just
/// without it. A CPU set naming no CPU of this machine is reported with -EINVAL.
///
/// Normal scheduling is restored when sched_priority goes back to 0 on reload; memory stays
/// locked once locked (munlockall would page the frame buffers out again for no gain).
std::vector<RealtimeOutcome> applyRealtime(const DaemonConfig& config);

}  // namespace edgetrack
