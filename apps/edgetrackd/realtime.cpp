// SPDX-License-Identifier: Apache-2.0
// Optional real-time settings of the daemon: CPU affinity, SCHED_FIFO priority, memory locking.
#include "apps/edgetrackd/realtime.h"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace edgetrack {

std::vector<RealtimeOutcome> applyRealtime(const DaemonConfig& config) {
  std::vector<RealtimeOutcome> out;
  if (!config.cpuAffinity.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (const int cpu : config.cpuAffinity) CPU_SET(cpu, &set);
    RealtimeOutcome o{"daemon.cpu_affinity", 0, ""};
    if (sched_setaffinity(0, sizeof(set), &set) != 0) {
      o.rc = -errno;
      o.message = fmt::format("cpu_affinity [{}] not applied: {}{}",
                              fmt::join(config.cpuAffinity, ", "), std::strerror(errno),
                              o.rc == -EINVAL ? " (none of these CPUs is online here)" : "");
    } else {
      o.message = fmt::format("running on CPUs [{}]", fmt::join(config.cpuAffinity, ", "));
    }
    out.push_back(o);
  }

  // Only touch the policy when asked for or when a reload turns it off again.
  const int policy = sched_getscheduler(0);
  if (config.schedPriority > 0 || policy == SCHED_FIFO) {
    sched_param param{};
    param.sched_priority = config.schedPriority;
    const int want = config.schedPriority > 0 ? SCHED_FIFO : SCHED_OTHER;
    RealtimeOutcome o{"daemon.sched_priority", 0, ""};
    if (sched_setscheduler(0, want, &param) != 0) {
      o.rc = -errno;
      o.message = fmt::format(
          "sched_priority {} not applied: {} (grant it with LimitRTPRIO={} and RestrictRealtime=no "
          "in a drop-in, see README.md \"Real time\")",
          config.schedPriority, std::strerror(errno), config.schedPriority);
    } else {
      o.message = want == SCHED_FIFO
                      ? fmt::format("scheduling SCHED_FIFO at priority {}", config.schedPriority)
                      : std::string("scheduling back to SCHED_OTHER");
    }
    out.push_back(o);
  }

  if (config.lockMemory) {
    RealtimeOutcome o{"daemon.lock_memory", 0, ""};
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
      o.rc = -errno;
      o.message = fmt::format(
          "lock_memory not applied: {} (grant it with LimitMEMLOCK=infinity in a drop-in, see "
          "README.md \"Real time\")",
          std::strerror(errno));
    } else {
      o.message = "memory locked (mlockall)";
    }
    out.push_back(o);
  }
  return out;
}

}  // namespace edgetrack
