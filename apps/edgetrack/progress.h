// SPDX-License-Identifier: Apache-2.0
// Progress of a long edgetrack command, as lines on stderr ("calibrate: 40/120 views searched").
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>

namespace edgetrack {

/// Counts one phase of a command's work and says how far it is, at most once a second. Silent
/// unless stderr is a terminal or the user asked (--progress), so logs and pipes stay as they were;
/// stdout is never written. A phase that ends within its first second prints nothing on a
/// terminal; with --progress its last line ("40/40") always comes.
class ProgressLine {
 public:
  /// @p command and @p what are borrowed for the object's life (string literals): the line reads
  /// "COMMAND: DONE/TOTAL WHAT". @p forced: --progress.
  ProgressLine(const char* command, const char* what, long total, bool forced)
      : command_(command),
        what_(what),
        total_(total),
        forced_(forced),
        enabled_(forced || ::isatty(STDERR_FILENO) == 1),
        last_(std::chrono::steady_clock::now()) {}

  /// @p done of the total are finished. @p detail (borrowed for the call; may be null) follows in
  /// parentheses, e.g. the item just done.
  void update(long done, const char* detail = nullptr) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    const bool last = done >= total_;
    if (last ? !(forced_ || printed_) : now - last_ < std::chrono::seconds(1)) return;
    last_ = now;
    printed_ = true;
    if (detail != nullptr) {
      std::fprintf(stderr, "%s: %ld/%ld %s (%s)\n", command_, done, total_, what_, detail);
    } else {
      std::fprintf(stderr, "%s: %ld/%ld %s\n", command_, done, total_, what_);
    }
    std::fflush(stderr);
  }

 private:
  const char* command_;
  const char* what_;
  long total_;
  bool forced_;
  bool enabled_;
  bool printed_ = false;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace edgetrack
