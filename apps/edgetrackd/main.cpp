// SPDX-License-Identifier: Apache-2.0
// edgetrackd: the daemon. Camera frames in, 6-DoF target poses out over LCM.
#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "apps/common/config.h"
#include "apps/common/exit_codes.h"
#include "apps/common/heap.h"
#include "apps/common/pipeline.h"
#include "apps/common/setup.h"
#include "common/clock.h"
#include "transport/lcm_bus.h"

namespace edgetrack {
namespace {

// Blocks the termination signals and returns a signalfd for them, so that shutdown is one more
// event the frame loop looks at rather than an asynchronous handler racing it.
int makeSignalFd() {
  sigset_t mask;
  sigemptyset(&mask);
  sigaddset(&mask, SIGINT);
  sigaddset(&mask, SIGTERM);
  if (pthread_sigmask(SIG_BLOCK, &mask, nullptr) != 0) return -errno;
  const int fd = signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC);
  return fd < 0 ? -errno : fd;
}

// Returns the signal number if a termination signal is pending, else 0.
int pendingSignal(int fd) {
  signalfd_siginfo info{};
  const ssize_t n = read(fd, &info, sizeof(info));
  return n == static_cast<ssize_t>(sizeof(info)) ? static_cast<int>(info.ssi_signo) : 0;
}

int runDaemon(const DaemonConfig& config) {
  const int sfd = makeSignalFd();
  if (sfd < 0) {
    spdlog::error("cannot set up signal handling: {}", std::strerror(-sfd));
    return kExitRuntime;
  }

  std::string error;
  auto parts = buildPipelineParts(config, &error);
  if (!parts) {
    spdlog::error("{}", error);
    close(sfd);
    return kExitConfig;
  }
  auto bus = LcmBus::create(config.lcm.url, &error);
  if (!bus) {
    spdlog::error("LCM: {}", error);
    close(sfd);
    return kExitRuntime;
  }
  Publisher publisher(
      *bus,
      PublisherChannels{config.lcm.poseChannel, config.lcm.statusChannel, config.lcm.truthChannel},
      config.cameraId);
  PipelineOptions options;
  options.cameraId = config.cameraId;
  options.statusPeriodUs = static_cast<int64_t>(config.statusPeriodS * 1e6);
  options.maxReprojectionPx = config.maxReprojectionPx;
  Pipeline pipeline(*parts->source, *parts->tracker, publisher, options);

  if (const int rc = parts->source->start(); rc < 0) {
    spdlog::error("source {}: cannot start: {}", parts->source->describe(), std::strerror(-rc));
    pipeline.setState(lcmt_status::STATE_ERROR);
    pipeline.publishStatusIfDue(monotonicUtime(), true);
    close(sfd);
    return kExitRuntime;
  }
  const SourceInfo info = parts->source->info();
  spdlog::info("running: source {} {}x{} {} at {} fps, {} target(s), LCM {}, channels {} {} {}",
               parts->source->describe(), info.width, info.height, pixelFormatName(info.format),
               info.nominalFps, config.targets.size(), config.lcm.url, config.lcm.poseChannel,
               config.lcm.statusChannel, config.lcm.truthChannel);

  int exitCode = kExitOk;
  pipeline.publishStatusIfDue(monotonicUtime(), true);
  for (;;) {
    if (const int sig = pendingSignal(sfd); sig != 0) {
      spdlog::info("received {}, stopping", strsignal(sig));
      break;
    }
    // The timeout bounds how long a signal waits when no frames come.
    const int rc = pipeline.step(100);
    if (rc == -EPIPE) {
      spdlog::info("source {} ended after {} frames", parts->source->describe(),
                   pipeline.framesProcessed());
      break;
    }
    if (rc < 0 && rc != -EAGAIN) {
      spdlog::error("source {}: {}", parts->source->describe(), std::strerror(-rc));
      pipeline.setState(lcmt_status::STATE_ERROR);
      exitCode = kExitRuntime;
      break;
    }
    pipeline.publishStatusIfDue(monotonicUtime());
  }
  if (exitCode == kExitOk) pipeline.setState(lcmt_status::STATE_STOPPING);
  pipeline.publishStatusIfDue(monotonicUtime(), true);
  parts->source->stop();
  spdlog::info("stopped: {} frames, {} poses published", pipeline.framesProcessed(),
               pipeline.posesPublished());
  close(sfd);
  return exitCode;
}

}  // namespace
}  // namespace edgetrack

int main(int argc, char** argv) {
  using namespace edgetrack;
  configureHeapForFrames();
  CLI::App app{"edgetrackd: camera frames in, 6-DoF poses of patterned targets out over LCM"};
  std::string configPath;
  std::string checkPath;
  std::string logLevel;
  app.add_option("-c,--config", configPath, "configuration file (TOML)");
  app.add_option("--check-config", checkPath,
                 "validate FILE, print the effective configuration and exit");
  app.add_option("--log-level", logLevel, "trace, debug, info, warn or error (overrides the file)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  app.set_version_flag("--version", std::string("edgetrackd ") + EDGETRACK_VERSION);
  CLI11_PARSE(app, argc, argv);

  auto logger = spdlog::stderr_color_mt("edgetrackd");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%^%l%$ %v");

  if (!checkPath.empty()) {
    std::string error;
    const auto config = loadConfig(checkPath, &error);
    if (!config) {
      std::fprintf(stderr, "edgetrackd: invalid configuration:\n%s\n", error.c_str());
      return kExitConfig;
    }
    if (auto parts = buildPipelineParts(*config, &error); !parts) {
      std::fprintf(stderr, "edgetrackd: invalid configuration:\n%s\n", error.c_str());
      return kExitConfig;
    }
    std::fputs(formatConfig(*config).c_str(), stdout);
    return kExitOk;
  }
  if (configPath.empty()) {
    std::fprintf(stderr, "edgetrackd: --config FILE is required (see --help)\n");
    return kExitUsage;
  }
  std::string error;
  const auto config = loadConfig(configPath, &error);
  if (!config) {
    std::fprintf(stderr, "edgetrackd: invalid configuration:\n%s\n", error.c_str());
    return kExitConfig;
  }
  spdlog::set_level(spdlog::level::from_str(logLevel.empty() ? config->logLevel : logLevel));
  return runDaemon(*config);
}
