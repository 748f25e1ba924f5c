// SPDX-License-Identifier: Apache-2.0
// A target's last two poses and the constant-velocity prediction every tracker makes from them.
#pragma once

#include "common/pose.h"

namespace edgetrack {

/// The pose one frame after `last`, moving as it moved from `previous` (constant velocity on
/// SE(3): T_next = T_last * (T_previous^-1 * T_last)); `last` itself without a previous pose.
Pose predictPose(const Pose& last, const Pose* previous);

/// The last two poses a tracker found in consecutive frames. Plain data, no allocation.
class PoseHistory {
 public:
  /// A pose found in the frame after the last one added (or the first after clear()).
  void add(const Pose& pose) {
    previous_ = last_;
    havePrevious_ = haveLast_;
    last_ = pose;
    haveLast_ = true;
  }
  /// A frame without the target: the next add() starts again from one pose.
  void clear() { haveLast_ = havePrevious_ = false; }
  bool empty() const { return !haveLast_; }
  const Pose& last() const { return last_; }
  /// Where the target is expected in the next frame; only when !empty().
  Pose predict() const { return predictPose(last_, havePrevious_ ? &previous_ : nullptr); }

 private:
  Pose last_;
  Pose previous_;
  bool haveLast_ = false;
  bool havePrevious_ = false;
};

}  // namespace edgetrack
