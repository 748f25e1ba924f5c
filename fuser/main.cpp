// SPDX-License-Identifier: Apache-2.0
// edgetrack-fuser: every camera's poses in, one world-frame state per target out, over LCM.
#include <poll.h>
#include <signal.h>
#include <time.h>

#include <algorithm>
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

#include "apps/common/exit_codes.h"
#include "apps/edgetrackd/logging.h"
#include "apps/edgetrackd/notifier.h"
#include "apps/edgetrackd/signal_fd.h"
#include "apps/edgetrackd/watchdog.h"
#include "common/clock.h"
#include "fuser/fuser_config.h"
#include "fuser/fusion_core.h"
#include "transport/lcm_bus.h"
#include "transport/message_source.h"

namespace edgetrack {
namespace {

// The loop wakes at least this often, so the watchdog hears from it while nothing arrives.
constexpr int64_t kMaxWaitUs = 100'000;
// Messages handled per wake-up before the deadlines are looked at again, so a flood on the
// network cannot starve the dead-camera check or the predicted output.
constexpr int kMaxMessagesPerWake = 64;
// How often the STATUS= line for systemctl status is refreshed.
constexpr int64_t kStatusLinePeriodUs = 1'000'000;

// LCM subscribes by regular expression: the channel's name, matched literally.
std::string literalRegex(const std::string& name) {
  std::string out;
  for (const char c : name) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '_' || c == '-' || c == '/';
    if (!plain) out += '\\';
    out += c;
  }
  return out;
}

std::string statusLine(const FusionCore& core, int64_t now) {
  int alive = 0;
  for (int i = 0; i < core.cameraCount(); ++i) alive += core.cameraAlive(i, now) ? 1 : 0;
  return fmt::format(
      "RUNNING: {}/{} cameras alive, {} targets seen, {} fused messages, {} malformed", alive,
      core.cameraCount(), core.targetCount(), core.fusedPublished(), core.malformedCount());
}

int run(const FuserConfig& config, SignalFd& signals) {
  SystemdNotifier notifier;
  ProgressWatchdog watchdog(notifier.watchdogUsec());
  if (watchdog.enabled()) {
    spdlog::info("systemd watchdog: {} ms, pinged every {} ms while the loop runs",
                 notifier.watchdogUsec() / 1000, watchdog.pingPeriodUsec() / 1000);
  }
  std::string error;
  auto bus = LcmBus::create(config.lcmUrl, &error);
  if (!bus) {
    spdlog::error("{}", error);
    notifier.stopping(fmt::format("ERROR: {}", error));
    return kExitRuntime;
  }
  // Published through liblcm; received, for udpm://, by our own checked receiver so that no
  // datagram from the network reaches liblcm's parser. Other providers (memq:// in tests) are one
  // LCM instance both ways.
  MessageSource* source = bus.get();
  std::unique_ptr<MessageSource> receiver;
  if (isUdpmUrl(resolveLcmUrl(config.lcmUrl))) {
    receiver = openMessageSource(config.lcmUrl, &error);
    if (!receiver) {
      spdlog::error("{}", error);
      notifier.stopping(fmt::format("ERROR: {}", error));
      return kExitRuntime;
    }
    source = receiver.get();
  }
  FusionCore core(config, *bus);
  for (const std::string& channel : core.inputChannels()) {
    const int rc = source->subscribeRaw(
        literalRegex(channel),
        [&core](const char* ch, const uint8_t* data, std::size_t size, int64_t) {
          // LCM's own stamp is CLOCK_REALTIME; the master clock is this host's
          // monotonic one.
          core.onMessage(ch, data, size, monotonicUtime());
        });
    if (rc < 0) {
      spdlog::error("cannot subscribe to {}: {}", channel, std::strerror(-rc));
      return kExitRuntime;
    }
  }
  const int lcmFd = source->fd();
  if (lcmFd < 0) {
    spdlog::error("LCM has no file descriptor to wait on: {}", std::strerror(-lcmFd));
    return kExitRuntime;
  }
  std::string cameras;
  for (const FuserCameraConfig& c : config.cameras) {
    cameras += fmt::format("{}camera {} ({} {})", cameras.empty() ? "" : ", ", c.cameraId,
                           c.poseChannel, c.statusChannel);
  }
  spdlog::info("running: LCM {}, {}; out {} {}{}", config.lcmUrl, cameras, config.fusedChannel,
               config.statusChannel,
               config.predictedChannel.empty()
                   ? std::string()
                   : fmt::format(", predicted {} at {} Hz", config.predictedChannel,
                                 config.predictedRateHz));
  core.tick(monotonicUtime(), wallUtime());
  notifier.ready(statusLine(core, monotonicUtime()));

  int exitCode = kExitOk;
  int64_t nextStatusLine = monotonicUtime() + kStatusLinePeriodUs;
  std::array<pollfd, 2> fds{pollfd{signals.fd(), POLLIN, 0}, pollfd{lcmFd, POLLIN, 0}};
  for (;;) {
    const int64_t now = monotonicUtime();
    const int64_t waitUs = std::clamp<int64_t>(core.nextDeadlineUtime() - now, 0, kMaxWaitUs);
    const timespec timeout{static_cast<time_t>(waitUs / 1'000'000),
                           static_cast<long>(waitUs % 1'000'000) * 1000};
    const int n = ppoll(fds.data(), fds.size(), &timeout, nullptr);
    if (n < 0 && errno != EINTR) {
      spdlog::error("poll: {}", std::strerror(errno));
      exitCode = kExitRuntime;
      break;
    }
    if (fds[0].revents & POLLIN) {
      const int sig = signals.pending();
      if (sig == SIGHUP) {
        spdlog::warn(
            "SIGHUP: edgetrack-fuser does not reload; restart it to apply a new "
            "configuration");
      } else if (sig != 0 && !signals.ignored(sig)) {
        spdlog::info("received {}, stopping", strsignal(sig));
        break;
      }
    }
    if (fds[1].revents & POLLIN) {
      for (int i = 0; i < kMaxMessagesPerWake; ++i) {
        const int rc = source->handleTimeout(0);
        if (rc == 0) break;
        if (rc < 0 && rc != -EINTR) {
          spdlog::error("LCM receive failed: {}", std::strerror(-rc));
          exitCode = kExitRuntime;
          break;
        }
      }
      if (exitCode != kExitOk) break;
    }
    const int64_t after = monotonicUtime();
    const ReceiveStats received = source->receiveStats();
    core.setTransportMalformed(static_cast<int64_t>(received.malformed + received.oversized));
    core.tick(after, wallUtime());
    if (watchdog.onProgress(after)) notifier.watchdogPing();
    if (after >= nextStatusLine) {
      notifier.status(statusLine(core, after));
      for (int id = core.takeSlowStatusWarning(); id >= 0; id = core.takeSlowStatusWarning()) {
        spdlog::warn(
            "camera {} publishes its status less often than camera_timeout_s ({} s): it will be "
            "reported dead whenever it sees no target; set its [daemon] status_period_s below {} s",
            id, config.cameraTimeoutS, config.cameraTimeoutS);
      }
      nextStatusLine = after + kStatusLinePeriodUs;
    }
  }
  notifier.stopping(exitCode == kExitOk ? "stopping" : "ERROR: LCM failed, stopping");
  spdlog::info("stopped: {} fused messages, {} status messages, {} predicted, {} malformed in",
               core.fusedPublished(), core.statusPublished(), core.predictedPublished(),
               core.malformedCount());
  return exitCode;
}

int refuseConfig(const std::string& error) {
  spdlog::error("edgetrack-fuser: invalid configuration:\n{}", error);
  return kExitConfig;
}

}  // namespace
}  // namespace edgetrack

int main(int argc, char** argv) {
  using namespace edgetrack;
  CLI::App app{
      "edgetrack-fuser: the poses of every camera in, one world-frame state per target "
      "out over LCM"};
  std::string configPath;
  std::string checkPath;
  std::string logLevel;
  app.add_option("-c,--config", configPath, "configuration file (TOML)");
  app.add_option("--check-config", checkPath,
                 "validate FILE (and its extrinsics files), print the effective configuration and "
                 "exit");
  app.add_option("--log-level", logLevel, "trace, debug, info, warn or error (overrides the file)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  app.set_version_flag("--version", std::string("edgetrack-fuser ") + EDGETRACK_VERSION);
  CLI11_PARSE(app, argc, argv);

  // A write to a closed socket or pipe is an error return where it happens, never the end.
  signal(SIGPIPE, SIG_IGN);

  if (!checkPath.empty()) {
    const auto logging = setUpDaemonLogging(stderrIsJournal(), "edgetrack-fuser");
    std::string error;
    const auto config = loadFuserConfig(checkPath, &error);
    if (!config) return refuseConfig(error);
    std::fputs(formatFuserConfig(*config).c_str(), stdout);
    return kExitOk;
  }

  // Before any thread exists (the logger's writer): threads inherit the blocked mask.
  SignalFd signals;
  const int signalRc = SignalFd::open(&signals);
  const auto logging = setUpDaemonLogging(stderrIsJournal(), "edgetrack-fuser");
  if (signalRc < 0) {
    spdlog::error("cannot set up signal handling: {}", std::strerror(-signalRc));
    return kExitRuntime;
  }
  if (configPath.empty()) {
    spdlog::error("edgetrack-fuser: --config FILE is required (see --help)");
    return kExitUsage;
  }
  std::string error;
  const auto config = loadFuserConfig(configPath, &error);
  if (!config) return refuseConfig(error);
  spdlog::set_level(spdlog::level::from_str(logLevel.empty() ? config->logLevel : logLevel));
  return run(*config, signals);
}
