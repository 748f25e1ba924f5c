// SPDX-License-Identifier: Apache-2.0
// Names of lcmt_status states, for logs, the STATUS= line and the monitor.
#include "transport/status_names.h"

#include "edgetrack/lcmt_status.hpp"

namespace edgetrack {

const char* stateName(int8_t state) {
  switch (state) {
    case lcmt_status::STATE_STARTING:
      return "STARTING";
    case lcmt_status::STATE_RUNNING:
      return "RUNNING";
    case lcmt_status::STATE_WAITING_FOR_CAMERA:
      return "WAITING_FOR_CAMERA";
    case lcmt_status::STATE_CAMERA_LOST:
      return "CAMERA_LOST";
    case lcmt_status::STATE_CALIBRATION_MISMATCH:
      return "CALIBRATION_MISMATCH";
    case lcmt_status::STATE_STOPPING:
      return "STOPPING";
    case lcmt_status::STATE_ERROR:
      return "ERROR";
  }
  return "INVALID";
}

}  // namespace edgetrack
