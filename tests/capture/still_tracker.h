// SPDX-License-Identifier: Apache-2.0
// The tracker both sides of the loop-video test use: the daemon's targets, frames taken one by one.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "apps/common/setup.h"

namespace edgetrack::test {

/// The configuration's targets as `edgetrack pose` builds them (stillImages): no time budget on
/// the full search and no tracking between frames. The daemon's budget makes a pose depend on the
/// CPU's speed (the VM's emulated one is ~20 times slower than the host's), and the comparison of
/// host and VM needs the same computation on both sides.
inline std::unique_ptr<Tracker> makeStillTracker(const DaemonConfig& config,
                                                 const CameraModel& camera, std::string* error) {
  std::vector<std::unique_ptr<TargetTracker>> targets;
  std::vector<std::shared_ptr<AprilTagDetector>> detectors;
  if (!makeTargetTrackers(config, targets, detectors, error, /*stillImages=*/true)) return nullptr;
  return Tracker::create(camera, std::move(targets), error);
}

}  // namespace edgetrack::test
