// SPDX-License-Identifier: Apache-2.0
// The two clocks every timestamp in edgetrack is taken from.
#include "common/clock.h"

#include <ctime>

namespace edgetrack {
namespace {
int64_t readUtime(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}
}  // namespace

int64_t monotonicUtime() { return readUtime(CLOCK_MONOTONIC); }
int64_t wallUtime() { return readUtime(CLOCK_REALTIME); }

}  // namespace edgetrack
