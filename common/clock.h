// SPDX-License-Identifier: Apache-2.0
// The two clocks every timestamp in edgetrack is taken from.
#pragma once

#include <cstdint>

namespace edgetrack {

/// Microseconds of CLOCK_MONOTONIC: exposure, availability and publish times on this host.
int64_t monotonicUtime();
/// Microseconds of CLOCK_REALTIME since the Unix epoch, for consumers on another host.
int64_t wallUtime();

}  // namespace edgetrack
