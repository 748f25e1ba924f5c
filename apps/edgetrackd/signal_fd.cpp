// SPDX-License-Identifier: Apache-2.0
// The daemons' signals as events: a signalfd that the main loop polls with everything else.
#include "apps/edgetrackd/signal_fd.h"

#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <spdlog/spdlog.h>

namespace edgetrack {

int SignalFd::open(SignalFd* out) {
  sigset_t mask;
  sigemptyset(&mask);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGUSR1, SIGUSR2, SIGALRM}) sigaddset(&mask, sig);
  if (pthread_sigmask(SIG_BLOCK, &mask, nullptr) != 0) return -errno;
  const int fd = signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC);
  if (fd < 0) return -errno;
  out->fd_.reset(fd);
  return 0;
}

int SignalFd::pending() const {
  signalfd_siginfo info{};
  const ssize_t n = read(fd_.get(), &info, sizeof(info));
  return n == static_cast<ssize_t>(sizeof(info)) ? static_cast<int>(info.ssi_signo) : 0;
}

int SignalFd::wait() {
  for (;;) {
    pollfd p{fd_.get(), POLLIN, 0};
    if (poll(&p, 1, -1) < 0 && errno != EINTR) return 0;
    if (const int sig = pending(); sig != 0 && !ignored(sig)) return sig;
  }
}

bool SignalFd::ignored(int sig) {
  if (sig != SIGUSR1 && sig != SIGUSR2 && sig != SIGALRM) return false;
  const uint32_t bit = 1u << static_cast<unsigned>(sig);
  if ((loggedIgnored_ & bit) == 0) {
    spdlog::warn("received {}: ignored (SIGTERM or SIGINT stops, SIGHUP reloads)", strsignal(sig));
    loggedIgnored_ |= bit;
  }
  return true;
}

}  // namespace edgetrack
