// SPDX-License-Identifier: Apache-2.0
// Names of lcmt_status states, for logs, the STATUS= line and the monitor.
#pragma once

#include <cstdint>

namespace edgetrack {

/// "RUNNING", "CAMERA_LOST", ...; "INVALID" for a value lcmt_status does not define.
const char* stateName(int8_t state);

}  // namespace edgetrack
