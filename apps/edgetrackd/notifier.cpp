// SPDX-License-Identifier: Apache-2.0
// The systemd notification protocol (sd_notify): READY, STATUS, RELOADING, STOPPING, WATCHDOG.
#include "apps/edgetrackd/notifier.h"

#include <cstdlib>

#include <fmt/format.h>
#include <systemd/sd-daemon.h>

namespace edgetrack {

SystemdNotifier::SystemdNotifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  enabled_ = socket != nullptr && socket[0] != '\0';
  uint64_t usec = 0;
  // > 0 only if WATCHDOG_USEC is set and WATCHDOG_PID (when set) is this process: a child of the
  // daemon must not ping for it. The variables are kept (unset_environment = 0) for re-reading.
  if (sd_watchdog_enabled(0, &usec) > 0) watchdogUsec_ = usec;
}

int SystemdNotifier::send(const std::string& message) {
  if (!enabled_) return 0;
  const int rc = sd_notify(0, message.c_str());
  // sd_notify returns > 0 on success, 0 when it had nowhere to send, -errno on failure.
  return rc < 0 ? rc : 0;
}

int SystemdNotifier::ready(const std::string& status) {
  return send(fmt::format("READY=1\nSTATUS={}", status));
}

int SystemdNotifier::status(const std::string& status) {
  return send(fmt::format("STATUS={}", status));
}

int SystemdNotifier::reloading(uint64_t monotonicUsec) {
  return send(fmt::format("RELOADING=1\nMONOTONIC_USEC={}\nSTATUS=reloading the configuration",
                          monotonicUsec));
}

int SystemdNotifier::stopping(const std::string& status) {
  return send(fmt::format("STOPPING=1\nSTATUS={}", status));
}

int SystemdNotifier::watchdogPing() { return send("WATCHDOG=1"); }

}  // namespace edgetrack
