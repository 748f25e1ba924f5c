// SPDX-License-Identifier: Apache-2.0
// Builds a configured pipeline's parts: the frame source and the tracker with its targets.
#include "apps/common/setup.h"

#include <numbers>

#include <fmt/format.h>

#include "sim_source/sim_source.h"
#include "tracker/board.h"
#include "tracker/camera_file.h"
#include "tracker/checkerboard_tracker.h"

namespace edgetrack {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

CheckerboardPattern patternOf(const TargetConfig& t) {
  CheckerboardPattern p;
  p.squaresX = t.innerCornersX + 1;
  p.squaresY = t.innerCornersY + 1;
  p.squareSizeM = t.squareSizeM;
  p.marginM = t.marginM;
  return p;
}

std::shared_ptr<const Trajectory> trajectoryOf(const SimSourceConfig& s,
                                               const CheckerboardPattern& board) {
  // Both motions move the board's centre, not its origin corner, so that it stays in view.
  const Eigen::Vector3d centre = checkerboardCentreM(board);
  if (s.motion == "static") {
    Pose pose;
    pose.orientation = orientationFromRollPitchYaw(
        {s.rollDeg * kDegToRad, s.pitchDeg * kDegToRad, s.yawDeg * kDegToRad});
    pose.positionM =
        Eigen::Vector3d(s.offsetXM, s.offsetYM, s.distanceM) - pose.orientation * centre;
    return std::make_shared<StaticTrajectory>(pose);
  }
  ScriptedTrajectoryParams p;
  p.pivotInTargetM = centre;
  p.nominalDistanceM = s.distanceM;
  p.depthAmplitudeM = s.depthAmplitudeM;
  p.lateralAmplitudeXM = s.lateralAmplitudeM;
  p.lateralAmplitudeYM = 0.6 * s.lateralAmplitudeM;
  p.maxTiltDeg = s.maxTiltDeg;
  p.rollAmplitudeDeg = s.maxRollDeg;
  p.periodS = s.periodS;
  return std::make_shared<ScriptedTrajectory>(p);
}

}  // namespace

CameraModel simCamera(const SimSourceConfig& sim) {
  return CameraModel::fromVerticalFov(sim.width, sim.height, sim.verticalFovDeg);
}

std::unique_ptr<PipelineParts> buildPipelineParts(const DaemonConfig& config, std::string* error) {
  auto parts = std::make_unique<PipelineParts>();
  const SimSourceConfig& s = config.sim;
  const CameraModel rendered = simCamera(s);
  if (config.calibrationPath.empty()) {
    parts->camera = rendered;
  } else {
    auto loaded = loadCameraFile(config.calibrationPath, error);
    if (!loaded) return nullptr;
    parts->camera = *loaded;
  }

  SimSource::Config sc;
  sc.camera = rendered;
  sc.fps = s.fps;
  sc.realtime = s.realtime;
  sc.frameLimit = s.frames;
  sc.background = s.background == "flat" ? Background::flat(0.5f, 0.5f, 0.5f) : Background::sky();
  std::vector<std::unique_ptr<TargetTracker>> targets;
  for (const TargetConfig& t : config.targets) {
    const BoardSpec spec{t.innerCornersX, t.innerCornersY, t.squareSizeM};
    CheckerboardOptions options;
    options.maxReprojectionErrorPx = config.maxReprojectionPx;
    auto tracker = CheckerboardTracker::create(t.id, spec, options, error);
    if (!tracker) {
      if (error) *error = fmt::format("{}: target {}: {}", config.path, t.id, *error);
      return nullptr;
    }
    targets.push_back(std::move(tracker));
    SimSource::Target st;
    st.id = t.id;
    st.board = patternOf(t);
    st.trajectory = trajectoryOf(s, st.board);
    sc.targets.push_back(std::move(st));
  }
  parts->source = SimSource::create(std::move(sc), error);
  if (!parts->source) return nullptr;
  parts->tracker = Tracker::create(parts->camera, std::move(targets), error);
  if (!parts->tracker) return nullptr;
  return parts;
}

}  // namespace edgetrack
