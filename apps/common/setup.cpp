// SPDX-License-Identifier: Apache-2.0
// Builds a configured pipeline's parts: the frame source and the tracker with its targets.
#include "apps/common/setup.h"

#include <numbers>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "capture/libcamera_source.h"
#include "capture/v4l2_source.h"
#include "sim_source/sim_source.h"
#include "tracker/apriltag.h"
#include "tracker/board.h"
#include "tracker/camera_file.h"
#include "tracker/checkerboard_tracker.h"

namespace edgetrack {
namespace {

// Longest a frame waits for a full search in the daemon: a little over one frame at 30 Hz, and
// within the 50 ms worst-case bound with the frame copy the worker needs.
constexpr double kDaemonSearchBudgetMs = 40;

constexpr double kDegToRad = std::numbers::pi / 180.0;

CheckerboardPattern patternOf(const TargetConfig& t) {
  CheckerboardPattern p;
  p.squaresX = t.innerCornersX + 1;
  p.squaresY = t.innerCornersY + 1;
  p.squareSizeM = t.squareSizeM;
  p.marginM = t.marginM;
  return p;
}

// Moves another trajectory by a fixed offset in the camera frame: targets side by side.
class OffsetTrajectory final : public Trajectory {
 public:
  OffsetTrajectory(std::shared_ptr<const Trajectory> inner, const Eigen::Vector3d& offsetM)
      : inner_(std::move(inner)), offsetM_(offsetM) {}
  Pose at(double tSeconds) const override {
    Pose p = inner_->at(tSeconds);
    p.positionM += offsetM_;
    return p;
  }

 private:
  std::shared_ptr<const Trajectory> inner_;
  Eigen::Vector3d offsetM_;
};

// A world-frame path seen from a camera placed in that world: cameraFromWorld * worldFromTarget.
class CameraFromWorldTrajectory final : public Trajectory {
 public:
  CameraFromWorldTrajectory(std::shared_ptr<const Trajectory> inWorld, const Pose& worldFromCamera)
      : inWorld_(std::move(inWorld)), cameraFromWorld_(worldFromCamera.isometry().inverse()) {}
  Pose at(double tSeconds) const override {
    return Pose::fromIsometry(cameraFromWorld_ * inWorld_->at(tSeconds).isometry());
  }

 private:
  std::shared_ptr<const Trajectory> inWorld_;
  Eigen::Isometry3d cameraFromWorld_;
};

// The configured motion of a target whose point `pivot` (target frame) should follow the path:
// a board's centre, a tag's or an object's origin.
std::shared_ptr<const Trajectory> trajectoryOf(const SimSourceConfig& s,
                                               const Eigen::Vector3d& pivot,
                                               const std::array<double, 3>& offset) {
  std::shared_ptr<const Trajectory> path;
  if (s.motion == "static") {
    Pose pose;
    pose.orientation = orientationFromRollPitchYaw(
        {s.rollDeg * kDegToRad, s.pitchDeg * kDegToRad, s.yawDeg * kDegToRad});
    pose.positionM =
        Eigen::Vector3d(s.offsetXM, s.offsetYM, s.distanceM) - pose.orientation * pivot;
    path = std::make_shared<StaticTrajectory>(pose);
  } else {
    ScriptedTrajectoryParams p;
    p.pivotInTargetM = pivot;
    p.nominalDistanceM = s.distanceM;
    p.depthAmplitudeM = s.depthAmplitudeM;
    p.lateralAmplitudeXM = s.lateralAmplitudeM;
    p.lateralAmplitudeYM = 0.6 * s.lateralAmplitudeM;
    p.maxTiltDeg = s.maxTiltDeg;
    p.rollAmplitudeDeg = s.maxRollDeg;
    p.periodS = s.periodS;
    path = std::make_shared<ScriptedTrajectory>(p);
  }
  if (offset != std::array<double, 3>{}) {
    path =
        std::make_shared<OffsetTrajectory>(path, Eigen::Vector3d(offset[0], offset[1], offset[2]));
  }
  // With a camera pose the path above is the world's (the offset too), seen from the camera.
  if (s.worldFromCamera)
    path = std::make_shared<CameraFromWorldTrajectory>(path, *s.worldFromCamera);
  return path;
}

PixelFormat pixelFormatOf(const std::string& fourcc) {
  if (fourcc == "YUYV") return PixelFormat::kYuyv;
  if (fourcc == "MJPG") return PixelFormat::kMjpeg;
  return PixelFormat::kGray8;
}

// The camera sources, wrapped so that a camera that is absent or unplugged is waited for.
std::unique_ptr<FrameSource> makeCameraSource(const DaemonConfig& config, std::string* error) {
  if (config.source == SourceKind::kV4l2) {
    const V4l2Settings& v = config.v4l2;
    V4l2SourceConfig vc;
    vc.device = v.device;
    vc.width = v.width;
    vc.height = v.height;
    vc.fps = v.fps;
    vc.format = pixelFormatOf(v.pixelFormat);
    vc.bufferCount = v.buffers;
    vc.input = v.input;
    vc.exposureUs = v.exposureUs;
    vc.gain = v.gain;
    vc.stallTimeoutMs = v.stallTimeoutMs;
    for (const auto& ctl : v.controls) vc.controls.push_back({ctl.name, ctl.value});
    auto source = V4l2Source::create(std::move(vc), error);
    if (!source) return nullptr;
    return std::make_unique<SupervisedSource>(std::move(source));
  }
  const LibcameraSettings& l = config.libcamera;
  LibcameraSourceConfig lc;
  lc.cameraId = l.cameraId;
  lc.width = l.width;
  lc.height = l.height;
  lc.format = l.pixelFormat == "YUYV" ? PixelFormat::kYuyv : PixelFormat::kGray8;
  lc.nv12Luma = l.pixelFormat == "NV12";
  lc.bufferCount = l.buffers;
  auto source = LibcameraSource::create(std::move(lc), error);
  if (!source) return nullptr;
  return std::make_unique<SupervisedSource>(std::move(source));
}

// `stillImages`: each frame an unrelated picture, so no tracking, no time or CPU budget, and
// each picture waits for its own detection. Otherwise detection runs beside the frame path
// unless the configuration gives frames a time to wait for it.
AprilTagOptions tagOptionsOf(const DaemonConfig& config, TagFamily family, bool stillImages) {
  AprilTagOptions o = config.apriltag;
  o.family = family;
  o.maxReprojectionErrorPx = config.maxReprojectionPx;
  o.trackingMode = o.trackingMode && !stillImages;
  o.background = !stillImages && o.detectBudgetMs == 0;
  if (stillImages) {
    o.detectBudgetMs = 0.0;
    o.maxCpuShare = 0.0;
  }
  return o;
}

// A tag or tagged-object target on the detector of its family (made on first use and shared, so
// a frame is detected once however many tag targets there are).
std::unique_ptr<TargetTracker> makeTagTarget(
    const DaemonConfig& config, const TargetConfig& t,
    std::vector<std::shared_ptr<AprilTagDetector>>& detectors, bool stillImages,
    std::string* error) {
  const TagFamily family = t.kind == "apriltag" ? t.family : t.layout.family;
  std::shared_ptr<AprilTagDetector> detector;
  for (const auto& d : detectors) {
    if (d->options().family == family) detector = d;
  }
  if (!detector) {
    detector = AprilTagDetector::create(tagOptionsOf(config, family, stillImages), error);
    if (!detector) {
      if (error)
        *error =
            fmt::format("{}: [apriltag] for {}: {}", config.path, tagFamilyName(family), *error);
      return nullptr;
    }
    detectors.push_back(detector);
  }
  std::unique_ptr<TargetTracker> tracker =
      t.kind == "apriltag" ? makeAprilTagTracker(t.id, detector, t.tagId, t.tagSizeM, error)
                           : makeTagBundleTracker(t.id, detector, t.layout, error);
  if (!tracker && error) *error = fmt::format("{}: target {}: {}", config.path, t.id, *error);
  return tracker;
}

}  // namespace

bool makeTargetTrackers(const DaemonConfig& config,
                        std::vector<std::unique_ptr<TargetTracker>>& targets,
                        std::vector<std::shared_ptr<AprilTagDetector>>& tagDetectors,
                        std::string* error, bool stillImages) {
  for (const TargetConfig& t : config.targets) {
    if (t.kind != "checkerboard") {
      auto tracker = makeTagTarget(config, t, tagDetectors, stillImages, error);
      if (!tracker) return false;
      targets.push_back(std::move(tracker));
      continue;
    }
    const BoardSpec spec{t.innerCornersX, t.innerCornersY, t.squareSizeM};
    CheckerboardOptions options;
    options.maxReprojectionErrorPx = config.maxReprojectionPx;
    // A frame never waits longer than this for the full search (OpenCV's can take minutes on a
    // noisy frame); the search goes on beside the pipeline and its result seeds tracking.
    options.searchBudgetMs = stillImages ? 0.0 : kDaemonSearchBudgetMs;
    options.trackingMode = !stillImages;
    options.detector = t.detector;
    options.fastCheck = t.fastCheck;
    options.centredProfilesBelowPx = t.centredProfilesBelowPx;
    auto tracker = CheckerboardTracker::create(t.id, spec, options, error);
    if (!tracker) {
      if (error) *error = fmt::format("{}: target {}: {}", config.path, t.id, *error);
      return false;
    }
    targets.push_back(std::move(tracker));
  }
  return true;
}

CameraModel simCamera(const SimSourceConfig& sim) {
  return CameraModel::fromVerticalFov(sim.width, sim.height, sim.verticalFovDeg);
}

std::unique_ptr<PipelineParts> buildPipelineParts(const DaemonConfig& config, std::string* error) {
  auto parts = std::make_unique<PipelineParts>();
  const SimSourceConfig& s = config.sim;
  const CameraModel rendered = simCamera(s);
  const bool camera = config.source != SourceKind::kSim;
  if (camera && config.calibrationPath.empty()) {
    if (error) {
      *error = fmt::format(
          "{}: camera.calibration: is required with a real camera (source.kind = "
          "\"{}\"): poses need its intrinsics",
          config.path, config.source == SourceKind::kV4l2 ? "v4l2" : "libcamera");
    }
    return nullptr;
  }
  if (config.calibrationPath.empty()) {
    parts->camera = rendered;
  } else {
    auto loaded = loadCameraFile(config.calibrationPath, error);
    if (!loaded) return nullptr;
    parts->camera = *loaded;
    // The tracker refuses every frame of another size; said here once, or the daemon would sit
    // in CALIBRATION_MISMATCH with nothing in its log.
    if (!camera && (loaded->width != rendered.width || loaded->height != rendered.height)) {
      spdlog::warn(
          "{}: the synthetic source renders {}x{} but the calibration {} is for {}x{}: no frame "
          "will be posed (status CALIBRATION_MISMATCH); set [source.sim] width and height to the "
          "calibration's",
          config.path, rendered.width, rendered.height, config.calibrationPath, loaded->width,
          loaded->height);
    }
  }

  SimSource::Config sc;
  sc.camera = rendered;
  sc.fps = s.fps;
  sc.realtime = s.realtime;
  sc.frameLimit = s.frames;
  sc.monotonicTimeBase = s.timeBase == "monotonic";
  sc.background = s.background == "flat" ? Background::flat(0.5f, 0.5f, 0.5f) : Background::sky();
  std::vector<std::unique_ptr<TargetTracker>> targets;
  if (!makeTargetTrackers(config, targets, parts->tagDetectors, error)) return nullptr;
  for (const TargetConfig& t : config.targets) {
    SimSource::Target st;
    st.id = t.id;
    if (t.kind == "checkerboard") {
      st.board = patternOf(t);
      // Both motions move the board's centre, not its origin corner, so that it stays in view.
      st.trajectory = trajectoryOf(s, checkerboardCentreM(st.board), t.simOffsetM);
    } else if (t.kind == "apriltag") {
      st.kind = SimSource::TargetKind::kAprilTag;
      st.tag = AprilTagPattern{t.family, t.tagId, t.tagSizeM, t.paperM};
      st.trajectory = trajectoryOf(s, Eigen::Vector3d::Zero(), t.simOffsetM);
    } else {
      st.kind = SimSource::TargetKind::kTaggedObject;
      st.layout = t.layout;
      st.trajectory = trajectoryOf(s, Eigen::Vector3d::Zero(), t.simOffsetM);
    }
    st.hiddenFromS = t.simHiddenS[0];
    st.hiddenToS = t.simHiddenS[1];
    st.hiddenPeriodS = s.motion == "scripted" ? s.periodS : 0.0;
    sc.targets.push_back(std::move(st));
  }
  if (camera) {
    // A frame of another size than the calibration's is never posed (the tracker refuses it and
    // the status says CALIBRATION_MISMATCH); a configuration that asks for one is refused here.
    const int w = config.source == SourceKind::kV4l2 ? config.v4l2.width : config.libcamera.width;
    const int h = config.source == SourceKind::kV4l2 ? config.v4l2.height : config.libcamera.height;
    if (w != parts->camera.width || h != parts->camera.height) {
      if (error) {
        *error = fmt::format(
            "{}: the source is configured for {}x{} but the calibration {} is for {}x{}",
            config.path, w, h, config.calibrationPath, parts->camera.width, parts->camera.height);
      }
      return nullptr;
    }
    parts->source = makeCameraSource(config, error);
    if (!parts->source) return nullptr;
  } else {
    parts->source = SimSource::create(std::move(sc), error);
    if (!parts->source) return nullptr;
  }
  parts->tracker = Tracker::create(parts->camera, std::move(targets), error);
  if (!parts->tracker) return nullptr;
  return parts;
}

}  // namespace edgetrack
