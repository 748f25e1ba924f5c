// SPDX-License-Identifier: Apache-2.0
// edgetrack view: a small web page of what the daemons publish (image, poses, rates, plots).
#include <signal.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

#include <httplib.h>

#include "apps/common/exit_codes.h"
#include "apps/edgetrack/commands.h"
#include "apps/edgetrack/view_page.h"
#include "apps/edgetrack/view_state.h"
#include "common/clock.h"
#include "transport/decode.h"
#include "transport/lcm_bus.h"
#include "transport/lcm_url.h"
#include "transport/snapshot_codec.h"

namespace edgetrack {
namespace {

constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";

struct ViewOptions {
  std::string listen = "127.0.0.1:8080";
  std::string url;  // empty: $LCM_DEFAULT_URL, else kDefaultUrl
  std::string poseChannel = "EDGETRACK_POSE";
  std::string statusChannel = "EDGETRACK_STATUS";
  std::string truthChannel = "EDGETRACK_TRUTH";
  std::string snapshotChannel = "EDGETRACK_SNAPSHOT";
  double timeoutS = 0;  // 0: until SIGINT or SIGTERM
};

std::atomic<bool> gStop{false};
void onSignal(int) { gStop = true; }

// "HOST:PORT" (PORT 0: any free port) into its parts; false when malformed.
bool parseListen(const std::string& text, std::string* host, int* port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) return false;
  *host = text.substr(0, colon);
  const char* begin = text.data() + colon + 1;
  const char* end = text.data() + text.size();
  const auto [stop, ec] = std::from_chars(begin, end, *port);
  return begin != end && ec == std::errc() && stop == end && *port >= 0 && *port <= 65535;
}

int runView(ViewOptions o) {
  std::string host;
  int port = 0;
  if (!parseListen(o.listen, &host, &port)) {
    std::fprintf(stderr, "edgetrack view: --listen %s: give HOST:PORT, e.g. 127.0.0.1:8080\n",
                 o.listen.c_str());
    return kExitUsage;
  }
  std::string urlSource = "--url";
  if (o.url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    urlSource = env != nullptr && *env != '\0' ? "LCM_DEFAULT_URL" : "the default";
    o.url = env != nullptr && *env != '\0' ? env : kDefaultUrl;
  }
  if (const std::string why = lcmUrlProblem(o.url, LcmUrlUse::kSubscribe); !why.empty()) {
    std::fprintf(stderr, "edgetrack view: %s: %s\n", urlSource.c_str(), why.c_str());
    return kExitUsage;
  }
  std::string error;
  auto bus = LcmBus::create(o.url, &error);
  if (!bus) {
    std::fprintf(stderr, "edgetrack view: LCM: %s\n", error.c_str());
    return kExitRuntime;
  }
  ViewState state;
  // Every message is decoded by the checked decoders: a malformed one is counted, never shown.
  // subscribeRaw returns 0 or -errno, so one failure makes the OR of the four negative.
  const int subscribed =
      bus->subscribeRaw(o.poseChannel,
                        [&](const char*, const uint8_t* d, std::size_t n, int64_t) {
                          lcmt_pose m{};
                          if (decode(d, n, &m) < 0) return state.onMalformed("pose");
                          state.onPose(m, monotonicUtime());
                        }) |
      bus->subscribeRaw(o.statusChannel,
                        [&](const char*, const uint8_t* d, std::size_t n, int64_t) {
                          lcmt_status m{};
                          if (decode(d, n, &m) < 0) return state.onMalformed("status");
                          state.onStatus(m, monotonicUtime());
                        }) |
      bus->subscribeRaw(o.truthChannel,
                        [&](const char*, const uint8_t* d, std::size_t n, int64_t) {
                          lcmt_truth m{};
                          if (decode(d, n, &m) < 0) return state.onMalformed("truth");
                          state.onTruth(m);
                        }) |
      bus->subscribeRaw(o.snapshotChannel,
                        [&](const char*, const uint8_t* d, std::size_t n, int64_t) {
                          lcmt_snapshot m{};
                          if (decodeSnapshot(d, n, &m) < 0) return state.onMalformed("snapshot");
                          state.onSnapshot(m, monotonicUtime());
                        });
  if (subscribed < 0) {
    std::fprintf(stderr, "edgetrack view: cannot subscribe\n");
    return kExitRuntime;
  }

  httplib::Server server;
  server.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(kViewPage, sizeof(kViewPage) - 1, "text/html; charset=utf-8");
  });
  server.Get("/state.json", [&state](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(state.stateJson(monotonicUtime()), "application/json");
  });
  server.Get("/snapshot.jpg", [&state](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    std::string jpeg;
    if (!state.snapshotJpeg(&jpeg)) {
      res.status = 404;
      res.set_content("no snapshot yet: is [snapshot] enabled in the daemon's configuration?\n",
                      "text/plain");
      return;
    }
    res.set_content(std::move(jpeg), "image/jpeg");
  });
  if (port == 0) {
    port = server.bind_to_any_port(host);
    if (port < 0) port = 0;
  } else if (!server.bind_to_port(host, port)) {
    port = 0;
  }
  if (port == 0) {
    std::fprintf(stderr, "edgetrack view: cannot listen on %s: %s\n", o.listen.c_str(),
                 std::strerror(errno));
    return kExitRuntime;
  }
  std::thread http([&server] { server.listen_after_bind(); });
  std::printf("edgetrack view: http://%s:%d/ (LCM %s, %s: %s %s %s %s)\n", host.c_str(), port,
              o.url.c_str(), urlSource.c_str(), o.poseChannel.c_str(), o.statusChannel.c_str(),
              o.truthChannel.c_str(), o.snapshotChannel.c_str());
  std::fflush(stdout);

  signal(SIGINT, onSignal);
  signal(SIGTERM, onSignal);
  int exitCode = kExitOk;
  const int64_t start = monotonicUtime();
  while (!gStop) {
    if (o.timeoutS > 0 && monotonicUtime() - start > o.timeoutS * 1e6) break;
    const int rc = bus->handleTimeout(100);
    if (rc < 0 && rc != -EINTR) {
      std::fprintf(stderr, "edgetrack view: LCM receive failed\n");
      exitCode = kExitRuntime;
      break;
    }
  }
  server.stop();
  http.join();
  return exitCode;
}

}  // namespace

CommandRunner addViewCommand(CLI::App& app) {
  auto o = std::make_shared<ViewOptions>();
  CLI::App* sub = app.add_subcommand(
      "view", "serve a web page of the daemons' poses, rates, status and annotated snapshots");
  sub->add_option("--listen", o->listen, "HOST:PORT to serve on (PORT 0: any free port)")
      ->capture_default_str();
  sub->add_option("--url", o->url,
                  "LCM URL to listen on (default: $LCM_DEFAULT_URL, else the daemon's default)");
  sub->add_option("--pose-channel", o->poseChannel)->capture_default_str();
  sub->add_option("--status-channel", o->statusChannel)->capture_default_str();
  sub->add_option("--truth-channel", o->truthChannel)->capture_default_str();
  sub->add_option("--snapshot-channel", o->snapshotChannel)->capture_default_str();
  sub->add_option("--timeout", o->timeoutS, "stop after this many seconds (0: never)")
      ->capture_default_str();
  return [o] { return runView(*o); };
}

}  // namespace edgetrack
