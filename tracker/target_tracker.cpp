// SPDX-License-Identifier: Apache-2.0
// The interface of one configured target's detector, as the Tracker drives it.
#include "tracker/target_tracker.h"

namespace edgetrack {

// Out of line so that the vtable has one home.
TargetTracker::~TargetTracker() = default;

}  // namespace edgetrack
