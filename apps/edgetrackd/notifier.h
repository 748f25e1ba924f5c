// SPDX-License-Identifier: Apache-2.0
// The systemd notification protocol (sd_notify): READY, STATUS, RELOADING, STOPPING, WATCHDOG.
#pragma once

#include <cstdint>
#include <string>

namespace edgetrack {

/// Talks to the service manager through $NOTIFY_SOCKET. Without that variable (a daemon started
/// by hand or by a test that does not care) every call is a no-op returning 0, so the daemon's
/// code has a single path whether or not systemd watches it.
///
/// Each call sends one datagram from the calling thread; none allocates apart from libsystemd's
/// own message assembly, and none is made per frame (the watchdog ping is rate-limited by
/// ProgressWatchdog). Errors are returned (-errno) and not logged: the caller decides.
class SystemdNotifier {
 public:
  /// Reads $NOTIFY_SOCKET and $WATCHDOG_USEC (and $WATCHDOG_PID) once.
  SystemdNotifier();

  /// True when a service manager listens ($NOTIFY_SOCKET is set).
  bool enabled() const { return enabled_; }
  /// The watchdog interval systemd asked for, in microseconds; 0 when there is no watchdog.
  uint64_t watchdogUsec() const { return watchdogUsec_; }

  /// "READY=1" with a STATUS= line: the pipeline runs (also after a reload, refused or not).
  int ready(const std::string& status);
  /// "STATUS=...": a one-line human-readable state (systemctl status shows it).
  int status(const std::string& status);
  /// "RELOADING=1" with MONOTONIC_USEC= (CLOCK_MONOTONIC, microseconds), as systemd 253's
  /// Type=notify-reload expects; earlier versions take RELOADING=1 alone.
  int reloading(uint64_t monotonicUsec);
  /// "STOPPING=1" with a STATUS= line.
  int stopping(const std::string& status);
  /// "WATCHDOG=1": call only when the frame loop made progress.
  int watchdogPing();

 private:
  int send(const std::string& message);

  bool enabled_ = false;
  uint64_t watchdogUsec_ = 0;
};

}  // namespace edgetrack
