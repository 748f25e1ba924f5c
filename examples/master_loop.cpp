// SPDX-License-Identifier: Apache-2.0
// An example master loop: edgetrack-fuser's targets predicted at 1 kHz by the client library.
//
//   master_loop [--url URL] [--channel EDGETRACK_FUSED] [--target ID] [--seconds S]
//
// A real master runs its physics step where this prints; the loop keeps its period on absolute
// CLOCK_MONOTONIC deadlines, the clock the fuser stamps its states with (run it on the fuser's
// host). Every 100th tick prints the target's predicted pose; the end prints what predict() cost.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <edgetrack/fused_target_client.h>

namespace {

int64_t nowUtime() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

int64_t nowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

const char* stateName(int8_t s) {
  static const char* const names[] = {"NONE", "ACQUIRED", "TRACKING", "COASTING", "LOST"};
  return s >= 0 && s <= 4 ? names[s] : "INVALID";
}

}  // namespace

int main(int argc, char** argv) {
  std::string url;  // LCM's default ($LCM_DEFAULT_URL, else its udpm group)
  std::string channel = "EDGETRACK_FUSED";
  int targetId = 7;
  double seconds = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--url") {
      url = argv[i + 1];
    } else if (key == "--channel") {
      channel = argv[i + 1];
    } else if (key == "--target") {
      targetId = std::atoi(argv[i + 1]);
    } else if (key == "--seconds") {
      seconds = std::atof(argv[i + 1]);
    } else {
      std::fprintf(stderr, "usage: %s [--url URL] [--channel C] [--target ID] [--seconds S]\n",
                   argv[0]);
      return 64;
    }
  }

  edgetrack::FusedTargetClient client;
  std::string error;
  if (client.start(url, channel, &error) < 0) {
    std::fprintf(stderr, "master_loop: %s\n", error.c_str());
    return 1;
  }
  const int64_t periodNs = 1'000'000;  // 1 kHz
  const long ticks = static_cast<long>(seconds * 1000);
  std::vector<int64_t> costNs;
  costNs.reserve(static_cast<std::size_t>(ticks));  // the loop itself allocates nothing
  long predicted = 0;
  long late = 0;
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  for (long tick = 0; tick < ticks; ++tick) {
    next.tv_nsec += periodNs;
    if (next.tv_nsec >= 1'000'000'000) {
      next.tv_nsec -= 1'000'000'000;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    const int64_t now = nowUtime();
    if (now - (static_cast<int64_t>(next.tv_sec) * 1'000'000 + next.tv_nsec / 1000) > 500) ++late;

    edgetrack::FusedPrediction p;
    const int64_t t0 = nowNs();
    const bool have = client.predict(targetId, now, &p);
    costNs.push_back(nowNs() - t0);
    if (!have) continue;
    ++predicted;
    // The physics step would run here, with p.positionM, p.orientationWxyz and p.covariance.
    if (tick % 100 == 0) {
      std::printf(
          "t %.3f s  target %d %-8s xyz [%8.4f %8.4f %8.4f] m  q [%7.4f %7.4f %7.4f %7.4f]  "
          "sigma_x %.2f mm  %.1f ms after its state\n",
          tick / 1000.0, p.targetId, stateName(p.state), p.positionM[0], p.positionM[1],
          p.positionM[2], p.orientationWxyz[0], p.orientationWxyz[1], p.orientationWxyz[2],
          p.orientationWxyz[3], 1e3 * std::sqrt(std::max(0.0, p.covariance[0])),
          (p.utime - p.stateUtime) / 1e3);
      std::fflush(stdout);
    }
  }
  client.stop();
  std::sort(costNs.begin(), costNs.end());
  const auto at = [&](double q) {
    return costNs.empty()
               ? 0
               : costNs[std::min(costNs.size() - 1, static_cast<std::size_t>(q * costNs.size()))];
  };
  std::printf(
      "summary %ld ticks at 1 kHz (%ld woke over 0.5 ms late), %ld with a prediction of target "
      "%d, %lld messages stored; predict() p50 %lld ns, p99 %lld ns, max %lld ns\n",
      ticks, late, predicted, targetId, static_cast<long long>(client.messagesStored()),
      static_cast<long long>(at(0.5)), static_cast<long long>(at(0.99)),
      static_cast<long long>(costNs.empty() ? 0 : costNs.back()));
  return predicted > 0 ? 0 : 1;
}
