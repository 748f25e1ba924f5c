// SPDX-License-Identifier: Apache-2.0
// The daemon's logging: stderr, with sd-daemon priority prefixes when journald reads it.
#pragma once

#include <memory>
#include <string>

#include <spdlog/formatter.h>
#include <spdlog/spdlog.h>

namespace edgetrack {

/// True when stderr is the stream journald gave this process: $JOURNAL_STREAM names the device
/// and inode of that stream, and stderr's fstat matches it (a shell redirect under a service
/// would not). Then each line is prefixed "<N>" (sd-daemon.h: SD_ERR is "<3>"), and journald
/// stores N as the entry's priority instead of the stream's default.
bool stderrIsJournal();

/// The syslog priority of an spdlog level: trace and debug 7, info 6, warn 4, error 3,
/// critical 2.
int syslogPriority(spdlog::level::level_enum level);

/// A formatter for the daemon's lines: "<N>message" for journald, "level message" (with colour
/// on a terminal) otherwise.
std::unique_ptr<spdlog::formatter> makeDaemonFormatter(bool journal);

/// Installs the default logger, named @p name (the program's): asynchronous, with one background
/// thread writing to stderr. The frame loop only enqueues; when the queue (8192 lines) is full the
/// oldest line is overwritten, so a stalled journald can never block the frame loop. Keep the
/// returned guard alive for the program's life: its destructor flushes and stops the writer thread.
struct LoggingGuard {
  LoggingGuard() = default;
  LoggingGuard(const LoggingGuard&) = delete;
  LoggingGuard& operator=(const LoggingGuard&) = delete;
  ~LoggingGuard();
};
std::unique_ptr<LoggingGuard> setUpDaemonLogging(bool journal, const char* name);

}  // namespace edgetrack
