// SPDX-License-Identifier: Apache-2.0
// The daemons' signals as events: a signalfd that the main loop polls with everything else.
#pragma once

#include <cstdint>

#include "common/unique_fd.h"

namespace edgetrack {

/// Owns the signalfd; the signals stay blocked for the process's life.
///
/// open() blocks SIGINT, SIGTERM and SIGHUP and reads them from a signalfd, so that shutdown and
/// reload are events the main loop looks at rather than asynchronous handlers racing it. SIGUSR1,
/// SIGUSR2 and SIGALRM go there too: their default action would end the daemon, and a stray
/// `kill -USR1` (log rotation scripts send it) must not stop it. Call open() before any thread
/// exists (the logger's writer, LCM's, Mesa's): threads inherit the blocked mask, so the signals
/// reach only the signalfd.
class SignalFd {
 public:
  /// @return 0, or -errno when the mask or the signalfd cannot be set up.
  static int open(SignalFd* out);

  /// For poll(): readable while a signal is pending. -1 before open().
  int fd() const { return fd_.get(); }

  /// The signal number if one is pending, else 0. Never blocks.
  int pending() const;

  /// Blocks until a signal that stops or reloads arrives and returns it.
  int wait();

  /// True for the signals the daemon takes no action on (SIGUSR1, SIGUSR2, SIGALRM); the first of
  /// each kind is logged as a warning.
  bool ignored(int sig);

 private:
  UniqueFd fd_;
  uint32_t loggedIgnored_ = 0;  // a bit per signal number already logged
};

}  // namespace edgetrack
