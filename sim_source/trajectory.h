// SPDX-License-Identifier: Apache-2.0
// Where a synthetic target is at each moment: a fixed pose or the scripted demo motion.
#pragma once

#include "common/pose.h"

namespace edgetrack {

/// A target's pose as a function of simulated time. Implementations are immutable and
/// allocation-free, so one trajectory may be shared by several sources and threads.
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  /// The pose (target frame -> camera frame) at tSeconds of simulated time.
  virtual Pose at(double tSeconds) const = 0;
};

class StaticTrajectory final : public Trajectory {
 public:
  explicit StaticTrajectory(const Pose& pose) : pose_(pose) {}
  Pose at(double tSeconds) const override;

 private:
  Pose pose_;
};

struct ScriptedTrajectoryParams {
  /// The target-frame point that follows the path and that the target rotates about; set it to
  /// checkerboardCentreM(board) to keep a board centred on its path.
  Eigen::Vector3d pivotInTargetM = Eigen::Vector3d::Zero();
  double nominalDistanceM = 0.3;     ///< mean depth of the pivot along the optical axis
  double depthAmplitudeM = 0.04;     ///< +- around nominalDistanceM
  double lateralAmplitudeXM = 0.05;  ///< +- along camera x (a 1:2 Lissajous figure with y)
  double lateralAmplitudeYM = 0.03;  ///< +- along camera y
  double maxTiltDeg = 25;            ///< largest angle between the target normal and the camera's z
  double rollAmplitudeDeg = 20;      ///< +- about the optical axis
  double periodS = 10;               ///< every motion repeats exactly after this
};

/// The demo motion: a smooth periodic path around nominalDistanceM. The pivot traces a 1:2
/// Lissajous figure across the view and breathes in depth once per period; the tilt's direction
/// sweeps once per period while its size swings between 0 and maxTiltDeg twice; the roll
/// oscillates once per period. Every term is a sinusoid of a multiple of 1/periodS, so position
/// and orientation are smooth and exactly periodic.
class ScriptedTrajectory final : public Trajectory {
 public:
  explicit ScriptedTrajectory(const ScriptedTrajectoryParams& params) : params_(params) {}
  Pose at(double tSeconds) const override;
  const ScriptedTrajectoryParams& params() const { return params_; }

 private:
  ScriptedTrajectoryParams params_;
};

}  // namespace edgetrack
