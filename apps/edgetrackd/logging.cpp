// SPDX-License-Identifier: Apache-2.0
// The daemon's logging: stderr, with sd-daemon priority prefixes when journald reads it.
#include "apps/edgetrackd/logging.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

#include <spdlog/async.h>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/stdout_sinks.h>

namespace edgetrack {
namespace {

// "%*" in the pattern: the "<N>" prefix sd-daemon(3) defines.
class PriorityFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    const char prefix[3] = {'<', static_cast<char>('0' + syslogPriority(msg.level)), '>'};
    dest.append(prefix, prefix + 3);
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return spdlog::details::make_unique<PriorityFlag>();
  }
};

}  // namespace

bool stderrIsJournal() {
  const char* env = std::getenv("JOURNAL_STREAM");
  if (env == nullptr) return false;
  unsigned long long dev = 0, ino = 0;
  if (std::sscanf(env, "%llu:%llu", &dev, &ino) != 2) return false;
  struct stat st {};
  if (fstat(STDERR_FILENO, &st) != 0) return false;
  return static_cast<unsigned long long>(st.st_dev) == dev &&
         static_cast<unsigned long long>(st.st_ino) == ino;
}

int syslogPriority(spdlog::level::level_enum level) {
  switch (level) {
    case spdlog::level::trace:
    case spdlog::level::debug:
      return 7;  // LOG_DEBUG
    case spdlog::level::info:
      return 6;  // LOG_INFO
    case spdlog::level::warn:
      return 4;  // LOG_WARNING
    case spdlog::level::err:
      return 3;  // LOG_ERR
    case spdlog::level::critical:
      return 2;  // LOG_CRIT
    default:
      return 6;
  }
}

std::unique_ptr<spdlog::formatter> makeDaemonFormatter(bool journal) {
  auto f = std::make_unique<spdlog::pattern_formatter>();
  if (journal) {
    // journald stamps time and unit itself; the level travels as the priority.
    f->add_flag<PriorityFlag>('*').set_pattern("%*%v");
  } else {
    f->set_pattern("%^%l%$ %v");
  }
  return f;
}

LoggingGuard::~LoggingGuard() { spdlog::shutdown(); }

std::unique_ptr<LoggingGuard> setUpDaemonLogging(bool journal, const char* name) {
  spdlog::init_thread_pool(8192, 1);
  spdlog::sink_ptr sink;
  if (journal) {
    sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  } else {
    sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  }
  sink->set_formatter(makeDaemonFormatter(journal));
  auto logger = std::make_shared<spdlog::async_logger>(
      name, sink, spdlog::thread_pool(), spdlog::async_overflow_policy::overrun_oldest);
  // Errors are rare and matter most when the daemon is about to exit: write them at once.
  logger->flush_on(spdlog::level::err);
  spdlog::set_default_logger(logger);
  return std::make_unique<LoggingGuard>();
}

}  // namespace edgetrack
