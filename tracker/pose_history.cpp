// SPDX-License-Identifier: Apache-2.0
// A target's last two poses and the constant-velocity prediction every tracker makes from them.
#include "tracker/pose_history.h"

namespace edgetrack {

Pose predictPose(const Pose& last, const Pose* previous) {
  if (previous == nullptr) return last;
  return Pose::fromIsometry(last.isometry() * (previous->isometry().inverse() * last.isometry()));
}

}  // namespace edgetrack
