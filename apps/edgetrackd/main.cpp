// SPDX-License-Identifier: Apache-2.0
// edgetrackd: the daemon. Camera frames in, 6-DoF target poses out over LCM.
#include <signal.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "apps/common/config.h"
#include "apps/common/exit_codes.h"
#include "apps/common/setup.h"
#include "apps/edgetrackd/logging.h"
#include "apps/edgetrackd/notifier.h"
#include "apps/edgetrackd/realtime.h"
#include "apps/edgetrackd/session.h"
#include "apps/edgetrackd/signal_fd.h"
#include "apps/edgetrackd/watchdog.h"
#include "common/clock.h"
#include "common/heap.h"
#include "pipeline/pipeline.h"

namespace edgetrack {
namespace {

struct Options {
  std::string configPath;
  std::string logLevel;  ///< from the command line; overrides the file's, also after a reload
  // Test-only (hidden from --help): after this many frames the loop stops iterating, as a hung
  // pipeline would, but still answers SIGTERM, so a test can watch the watchdog pings stop.
  uint64_t testStallAfterFrames = 0;
};

void setLogLevel(const Options& options, const DaemonConfig& config) {
  spdlog::set_level(
      spdlog::level::from_str(options.logLevel.empty() ? config.logLevel : options.logLevel));
}

// Applies the real-time settings; returns false when the configuration names CPUs this machine
// does not have (a configuration error), true otherwise (refusals for lack of permission are
// logged as warnings: the daemon runs without them).
bool applyRealtimeSettings(const DaemonConfig& config) {
  bool ok = true;
  for (const RealtimeOutcome& o : applyRealtime(config)) {
    if (o.rc == 0) {
      spdlog::info("{}: {}", config.path, o.message);
    } else if (o.rc == -EINVAL) {
      spdlog::error("{}: {}: {}", config.path, o.setting, o.message);
      ok = false;
    } else {
      spdlog::warn("{}: {}: {}", config.path, o.setting, o.message);
    }
  }
  return ok;
}

// Tags seen whose id no target is configured for: each is logged once, with the fix.
void logUnconfiguredTags(Session& s) {
  for (const auto& detector : s.tagDetectors()) {
    std::array<int, 16> ids{};
    const int n = detector->takeNewUnconfiguredIds(ids.data(), static_cast<int>(ids.size()));
    for (int i = 0; i < n; ++i) {
      spdlog::warn(
          "{} id {} is in view but no target has it, so it is not posed (add a [[target]] "
          "with kind = \"apriltag\", tag_id = {} and its size_m)",
          tagFamilyName(detector->options().family), ids[static_cast<std::size_t>(i)],
          ids[static_cast<std::size_t>(i)]);
    }
  }
}

void logRunning(Session& s) {
  const DaemonConfig& c = s.config();
  for (const auto& detector : s.tagDetectors()) {
    if (detector->options().family == TagFamily::kTag16h5) {
      spdlog::warn(
          "tag16h5 has a minimum Hamming distance of 5: expect false detections in "
          "clutter; prefer tag36h11 (or raise [apriltag] min_decision_margin)");
    }
  }
  const SourceInfo info = s.source().info();
  spdlog::info("running: source {} {}x{} {} at {} fps, {} target(s), LCM {}, channels {} {} {}",
               s.source().describe(), info.width, info.height, pixelFormatName(info.format),
               info.nominalFps, c.targets.size(), c.lcm.url, c.lcm.poseChannel, c.lcm.statusChannel,
               c.lcm.truthChannel);
}

// Builds and starts a session from a validated configuration. Returns nullptr with *error and
// *exitCode set.
std::unique_ptr<Session> startSession(const DaemonConfig& config, std::string* error,
                                      int* exitCode) {
  auto parts = buildPipelineParts(config, error);
  if (!parts) {
    *exitCode = kExitConfig;
    return nullptr;
  }
  return Session::start(config, std::move(parts), error, exitCode);
}

// SIGHUP: re-reads the file the daemon was started with. A file that does not validate is
// refused and the running pipeline is not touched. A valid one replaces the pipeline (the source
// is stopped first: a camera cannot be opened twice); if the new one cannot start, the previous
// configuration is started again. Returns 0, or the exit code when neither could start.
int reload(const Options& options, SystemdNotifier& notifier, std::unique_ptr<Session>& session) {
  notifier.reloading(static_cast<uint64_t>(monotonicUtime()));
  spdlog::info("SIGHUP: reloading {}", options.configPath);
  std::string error;
  const auto config = loadConfig(options.configPath, &error);
  std::unique_ptr<PipelineParts> parts;
  if (config) parts = buildPipelineParts(*config, &error);
  if (!config || !parts) {
    spdlog::error("reload refused, the running configuration stays in use: {}", error);
    session->setStatusNote("last reload refused (see log)");
    notifier.ready(session->statusLine(monotonicUtime()));
    return 0;
  }
  const DaemonConfig previous = session->config();
  session->pipeline().setState(lcmt_status::STATE_STOPPING);
  session->pipeline().publishStatusIfDue(monotonicUtime(), true);
  session.reset();

  int exitCode = kExitOk;
  if (applyRealtimeSettings(*config)) {
    session = Session::start(*config, std::move(parts), &error, &exitCode);
  } else {
    error = "cpu_affinity names no CPU of this machine";
  }
  if (!session) {
    spdlog::error("reload: the new configuration cannot start ({}); going back to the previous one",
                  error);
    applyRealtimeSettings(previous);
    session = startSession(previous, &error, &exitCode);
    if (!session) {
      spdlog::error("the previous configuration cannot start either: {}", error);
      notifier.stopping(fmt::format("ERROR: {}", error));
      return exitCode == kExitOk ? kExitRuntime : exitCode;
    }
    session->setStatusNote(
        "last reload could not start, previous configuration restored (see log)");
  } else {
    setLogLevel(options, *config);
    spdlog::info("reloaded {}", options.configPath);
  }
  logRunning(*session);
  session->pipeline().publishStatusIfDue(monotonicUtime(), true);
  notifier.ready(session->statusLine(monotonicUtime()));
  return 0;
}

int runDaemon(const Options& options, const DaemonConfig& initial, SignalFd& signals) {
  SystemdNotifier notifier;
  ProgressWatchdog watchdog(notifier.watchdogUsec());
  if (watchdog.enabled()) {
    spdlog::info("systemd watchdog: {} ms, pinged every {} ms while frames flow",
                 notifier.watchdogUsec() / 1000, watchdog.pingPeriodUsec() / 1000);
  }

  if (!applyRealtimeSettings(initial)) return kExitConfig;
  std::string error;
  int exitCode = kExitOk;
  std::unique_ptr<Session> session = startSession(initial, &error, &exitCode);
  if (!session) {
    spdlog::error("{}", error);
    notifier.stopping(fmt::format("ERROR: {}", error));
    return exitCode;
  }
  logRunning(*session);
  session->pipeline().publishStatusIfDue(monotonicUtime(), true);
  notifier.ready(session->statusLine(monotonicUtime()));

  int64_t nextStatusLineUtime = monotonicUtime();
  for (;;) {
    if (const int sig = signals.pending(); sig != 0 && signals.ignored(sig)) {
      continue;
    } else if (sig == SIGHUP) {
      exitCode = reload(options, notifier, session);
      if (exitCode != kExitOk) return exitCode;
      continue;
    } else if (sig != 0) {
      spdlog::info("received {}, stopping", strsignal(sig));
      break;
    }
    Pipeline& pipeline = session->pipeline();
    if (options.testStallAfterFrames > 0 &&
        pipeline.framesProcessed() >= options.testStallAfterFrames) {
      spdlog::warn("--test-stall-after-frames: the frame loop stalls now (test only)");
      const int sig = signals.wait();
      spdlog::info("received {}, stopping", strsignal(sig));
      break;
    }
    // The timeout bounds how long a signal waits when no frames come.
    const int rc = pipeline.step(100);
    if (rc == -EPIPE) {
      spdlog::info("source {} ended after {} frames", session->source().describe(),
                   pipeline.framesProcessed());
      break;
    }
    // A camera that went away (or is not there yet) is the supervisor's: its dequeue says "no
    // frame" while it reopens with backoff, no pose is published, and the status channel and
    // STATUS= line say CAMERA_LOST or WAITING_FOR_CAMERA; the watchdog keeps being fed.
    pipeline.setState(reportedState(session->source().counters(), pipeline.state()));
    if (rc < 0 && rc != -EAGAIN) {
      spdlog::error("source {}: {}", session->source().describe(), std::strerror(-rc));
      pipeline.setState(lcmt_status::STATE_ERROR);
      exitCode = kExitRuntime;
      break;
    }
    const int64_t now = monotonicUtime();
    // An iteration came back (a frame, or a dequeue timeout): the loop is alive.
    if (watchdog.onProgress(now)) notifier.watchdogPing();
    pipeline.publishStatusIfDue(now);
    if (now >= nextStatusLineUtime + static_cast<int64_t>(session->config().statusPeriodS * 1e6)) {
      notifier.status(session->statusLine(now));
      logUnconfiguredTags(*session);
      nextStatusLineUtime = now;
    }
  }
  Pipeline& pipeline = session->pipeline();
  if (exitCode == kExitOk) pipeline.setState(lcmt_status::STATE_STOPPING);
  notifier.stopping(exitCode == kExitOk ? "stopping" : "ERROR: source failed, stopping");
  pipeline.publishStatusIfDue(monotonicUtime(), true);
  const uint64_t frames = pipeline.framesProcessed();
  const uint64_t poses = pipeline.posesPublished();
  session.reset();
  spdlog::info("stopped: {} frames, {} poses published", frames, poses);
  return exitCode;
}

// Configuration errors go through the logger so journald files them at priority "err".
int refuseConfig(const std::string& error) {
  spdlog::error("edgetrackd: invalid configuration:\n{}", error);
  return kExitConfig;
}

}  // namespace
}  // namespace edgetrack

int main(int argc, char** argv) {
  using namespace edgetrack;
  configureHeapForFrames();
  CLI::App app{"edgetrackd: camera frames in, 6-DoF poses of patterned targets out over LCM"};
  Options options;
  std::string checkPath;
  app.add_option("-c,--config", options.configPath,
                 "configuration file (TOML); SIGHUP re-reads it");
  app.add_option("--check-config", checkPath,
                 "validate FILE, print the effective configuration and exit");
  app.add_option("--log-level", options.logLevel,
                 "trace, debug, info, warn or error (overrides the file)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  // Test-only, hidden from --help (an empty group): see Options::testStallAfterFrames.
  app.add_option("--test-stall-after-frames", options.testStallAfterFrames,
                 "TEST ONLY: stall the frame loop after N frames")
      ->group("");
  app.set_version_flag("--version", std::string("edgetrackd ") + EDGETRACK_VERSION);
  CLI11_PARSE(app, argc, argv);

  // A write to a closed socket or pipe (an LCM peer gone, a closed stdout) is an error return
  // to handle where it happens, never the end of the daemon.
  signal(SIGPIPE, SIG_IGN);

  // --check-config runs with the signals' default actions, so Ctrl-C still interrupts it.
  if (!checkPath.empty()) {
    const auto logging = setUpDaemonLogging(stderrIsJournal(), "edgetrackd");
    std::string error;
    const auto config = loadConfig(checkPath, &error);
    if (!config) return refuseConfig(error);
    if (auto parts = buildPipelineParts(*config, &error); !parts) return refuseConfig(error);
    std::fputs(formatConfig(*config).c_str(), stdout);
    return kExitOk;
  }

  // Before any thread exists (the logger's writer, LCM's, Mesa's): threads inherit the blocked
  // mask, so SIGTERM and SIGHUP reach only the signalfd.
  SignalFd signals;
  const int signalRc = SignalFd::open(&signals);
  const auto logging = setUpDaemonLogging(stderrIsJournal(), "edgetrackd");
  if (signalRc < 0) {
    spdlog::error("cannot set up signal handling: {}", std::strerror(-signalRc));
    return kExitRuntime;
  }
  if (options.configPath.empty()) {
    spdlog::error("edgetrackd: --config FILE is required (see --help)");
    return kExitUsage;
  }
  std::string error;
  const auto config = loadConfig(options.configPath, &error);
  if (!config) return refuseConfig(error);
  setLogLevel(options, *config);
  return runDaemon(options, *config, signals);
}
