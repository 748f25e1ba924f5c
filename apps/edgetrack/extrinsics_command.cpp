// SPDX-License-Identifier: Apache-2.0
// edgetrack extrinsics: a camera's pose in the world, from a reference target or jointly.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apps/common/config.h"
#include "apps/common/exit_codes.h"
#include "apps/common/image_file.h"
#include "apps/common/setup.h"
#include "apps/edgetrack/commands.h"
#include "calibration/joint_extrinsics.h"
#include "calibration/reference_extrinsics.h"
#include "common/clock.h"
#include "common/toml_reader.h"
#include "fusion/extrinsics.h"
#include "tracker/board.h"
#include "tracker/camera_file.h"
#include "tracker/checkerboard_tracker.h"
#include "tracker/tracker.h"
#include "transport/decode.h"
#include "transport/lcm_url.h"
#include "transport/message_source.h"

namespace edgetrack {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180;
constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";

struct ReferenceCliOptions {
  std::string cameraPath;
  std::string configPath;
  int targetId = -1;  // -1: the only (first) target
  std::string board = "9x6:0.025";
  std::vector<double> targetPose;  // x y z qw qx qy qz
  std::string targetPoseFile;
  std::vector<std::string> images;
  bool lcm = false;
  std::string url;
  std::string channel = "EDGETRACK_POSE";
  int frames = 100;
  double timeoutS = 30;
  int cameraId = 0;
  int minFrames = 10;
  double maxSpreadMm = 1.0;
  double maxSpreadDeg = 0.1;
  std::string outPath;
  std::string method;
};

struct JointCliOptions {
  std::string imagesDir;
  std::vector<std::string> cameras;  // ID=CALIBRATION
  std::string board = "9x6:0.025";
  int referenceId = -1;
  std::string anchorPath;
  std::string outDir;
  double robustPx = 1.0;
  double outlierFactor = 5.0;
  double maxFrameRmsPx = 1.0;
  std::string method;
};

std::string utcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

void printPose(const char* what, const PoseWithCovariance& p) {
  const Eigen::Quaterniond q = p.pose.orientation.normalized();
  const double s = q.w() < 0 ? -1 : 1;
  const Eigen::Matrix<double, 6, 1> sigma = p.covariance.diagonal().cwiseMax(0).cwiseSqrt();
  std::printf("%s: position %.5f %.5f %.5f m, orientation (w x y z) %.7f %.7f %.7f %.7f\n", what,
              p.pose.positionM.x(), p.pose.positionM.y(), p.pose.positionM.z(), s * q.w(),
              s * q.x(), s * q.y(), s * q.z());
  std::printf("  1-sigma: position %.3f %.3f %.3f mm, angle %.4f %.4f %.4f degree (x y z)\n",
              sigma[0] * 1e3, sigma[1] * 1e3, sigma[2] * 1e3, sigma[3] / kDeg, sigma[4] / kDeg,
              sigma[5] / kDeg);
}

// Image files: the files given, and the images (sorted) in the folders given.
bool imageFiles(const std::vector<std::string>& given, std::vector<std::string>& out,
                std::string* error) {
  for (const std::string& g : given) {
    std::error_code ec;
    if (!std::filesystem::is_directory(g, ec)) {
      out.push_back(g);
      continue;
    }
    std::vector<std::string> inDir;
    for (const auto& e : std::filesystem::directory_iterator(g, ec)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".pgm")
        inDir.push_back(e.path().string());
    }
    if (ec) {
      *error = fmt::format("{}: {}", g, ec.message());
      return false;
    }
    std::sort(inDir.begin(), inDir.end());
    out.insert(out.end(), inDir.begin(), inDir.end());
  }
  return true;
}

// The target's pose in the world (and its covariance) from --target-pose or --target-pose-file.
bool targetPoseOf(const ReferenceCliOptions& o, Pose& pose, Matrix6d& covariance,
                  std::string* error) {
  covariance.setZero();
  if (!o.targetPose.empty() == !o.targetPoseFile.empty()) {
    *error = "give exactly one of --target-pose and --target-pose-file";
    return false;
  }
  std::array<double, 3> t{};
  std::array<double, 4> q{};
  double positionSigmaM = 0, angleSigmaDeg = 0;
  if (!o.targetPose.empty()) {
    std::copy(o.targetPose.begin(), o.targetPose.begin() + 3, t.begin());
    std::copy(o.targetPose.begin() + 3, o.targetPose.end(), q.begin());
  } else {
    std::string text;
    if (!readTextFile(o.targetPoseFile, &text, error)) return false;
    const auto ok = parseTomlText(text, o.targetPoseFile, error, [&](const toml::value& root) {
      TomlTableReader r(root, "", o.targetPoseFile);
      if (r.find("position_m") == nullptr) r.fail(root, "position_m", "missing");
      if (r.find("orientation_wxyz") == nullptr) r.fail(root, "orientation_wxyz", "missing");
      r.getArray("position_m", t, -1e4, 1e4);
      r.getArray("orientation_wxyz", q, -1, 1);
      r.getDouble("position_sigma_m", positionSigmaM, 0, 1);
      r.getDouble("angle_sigma_deg", angleSigmaDeg, 0, 90);
      r.finish();
      return true;
    });
    if (!ok) return false;
  }
  const Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
  if (std::abs(quat.norm() - 1) > 1e-6) {
    *error = fmt::format("the target's orientation (w x y z) must be a unit quaternion, norm {}",
                         quat.norm());
    return false;
  }
  pose.positionM = Eigen::Vector3d(t[0], t[1], t[2]);
  pose.orientation = quat.normalized();
  covariance.diagonal().head<3>().setConstant(positionSigmaM * positionSigmaM);
  covariance.diagonal().tail<3>().setConstant(std::pow(angleSigmaDeg * kDeg, 2));
  return true;
}

PoseSample sampleOf(const TargetObservation& obs, std::string name) {
  PoseSample s;
  s.name = std::move(name);
  s.cameraFromTarget = obs.pose;
  s.flags = obs.flags;
  s.covarianceValid = obs.covarianceValid;
  for (int k = 0; k < 36; ++k) s.covariance(k / 6, k % 6) = obs.covariance[k];
  return s;
}

int samplesFromImages(const ReferenceCliOptions& o, std::vector<PoseSample>& samples,
                      std::string& label) {
  std::string error;
  DaemonConfig config;
  if (!o.configPath.empty()) {
    auto loaded = loadConfig(o.configPath, &error);
    if (!loaded) {
      std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
      return kExitConfig;
    }
    config = std::move(*loaded);
  } else {
    const auto board = BoardSpec::parse(o.board, &error);
    if (!board) {
      std::fprintf(stderr, "edgetrack extrinsics: --board %s: %s\n", o.board.c_str(),
                   error.c_str());
      return kExitUsage;
    }
    config.path = "edgetrack extrinsics";
    TargetConfig t;
    t.innerCornersX = board->innerCornersX;
    t.innerCornersY = board->innerCornersY;
    t.squareSizeM = board->squareSizeM;
    config.targets.push_back(t);
  }
  std::size_t index = 0;
  if (o.targetId >= 0) {
    index = config.targets.size();
    for (std::size_t i = 0; i < config.targets.size(); ++i)
      if (config.targets[i].id == o.targetId) index = i;
    if (index == config.targets.size()) {
      std::fprintf(stderr, "edgetrack extrinsics: %s has no target %d\n", config.path.c_str(),
                   o.targetId);
      return kExitConfig;
    }
  }
  const TargetConfig& target = config.targets[index];
  label = target.kind == "checkerboard" ? fmt::format("board {}x{}:{}", target.innerCornersX,
                                                      target.innerCornersY, target.squareSizeM)
                                        : fmt::format("{} target {}", target.kind, target.id);
  const std::string cameraPath = o.cameraPath.empty() ? config.calibrationPath : o.cameraPath;
  if (cameraPath.empty()) {
    std::fprintf(stderr, "edgetrack extrinsics: --camera FILE is required with --images\n");
    return kExitUsage;
  }
  const auto camera = loadCameraFile(cameraPath, &error);
  if (!camera) {
    std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
    return kExitConfig;
  }
  std::vector<std::unique_ptr<TargetTracker>> targets;
  std::vector<std::shared_ptr<AprilTagDetector>> detectors;
  std::unique_ptr<Tracker> tracker;
  if (makeTargetTrackers(config, targets, detectors, &error, /*stillImages=*/true))
    tracker = Tracker::create(*camera, std::move(targets), &error);
  if (!tracker) {
    std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
    return kExitConfig;
  }
  std::vector<std::string> files;
  if (!imageFiles(o.images, files, &error)) {
    std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
    return kExitDataError;
  }
  const auto jpeg = MjpegDecoder::create(&error);
  if (!jpeg) {
    std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
    return kExitRuntime;
  }
  TrackResult result;
  for (const std::string& path : files) {
    const cv::Mat gray = readGrayImage(path, *jpeg, &error);
    if (gray.empty()) {
      std::fprintf(stderr, "edgetrack extrinsics: %s: %s\n", path.c_str(), error.c_str());
      return kExitDataError;
    }
    if (gray.cols != camera->width || gray.rows != camera->height) {
      std::fprintf(stderr,
                   "edgetrack extrinsics: %s: image is %dx%d but the calibration is for %dx%d\n",
                   path.c_str(), gray.cols, gray.rows, camera->width, camera->height);
      return kExitDataError;
    }
    FrameView view;
    view.data = gray.data;
    view.width = gray.cols;
    view.height = gray.rows;
    view.strideBytes = static_cast<int>(gray.step[0]);
    view.sizeBytes = gray.step[0] * static_cast<std::size_t>(gray.rows);
    view.format = PixelFormat::kGray8;
    tracker->reset();
    tracker->process(view, result);
    const TargetObservation& obs = result.targets[index];
    if (!obs.found) {
      // A frame without the target is reported and skipped; too few left is refused later.
      std::fprintf(stderr, "edgetrack extrinsics: %s: the target was not found; skipped\n",
                   path.c_str());
      continue;
    }
    samples.push_back(sampleOf(obs, path));
  }
  return kExitOk;
}

int samplesFromLcm(const ReferenceCliOptions& o, std::vector<PoseSample>& samples,
                   std::string& label) {
  std::string url = o.url;
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = env != nullptr && *env != '\0' ? env : kDefaultUrl;
  }
  if (const std::string why = lcmUrlProblem(url, LcmUrlUse::kSubscribe); !why.empty()) {
    std::fprintf(stderr, "edgetrack extrinsics: %s: %s\n", url.c_str(), why.c_str());
    return kExitUsage;
  }
  std::string error;
  auto bus = openMessageSource(url, &error);  // udpm://: our checked receiver, not liblcm
  if (!bus) {
    std::fprintf(stderr, "edgetrack extrinsics: LCM: %s\n", error.c_str());
    return kExitRuntime;
  }
  label = o.targetId >= 0 ? fmt::format("target {} over LCM", o.targetId) : "target over LCM";
  const int rc = bus->subscribeRaw(
      o.channel, [&](const char*, const uint8_t* data, std::size_t size, int64_t) {
        lcmt_pose msg;
        if (decode(data, size, &msg) != 0) return;
        if (msg.camera_id != o.cameraId) return;
        if (o.targetId >= 0 && msg.target_id != o.targetId) return;
        if (static_cast<int>(samples.size()) >= o.frames) return;
        PoseSample s;
        s.name = fmt::format("sequence {}", msg.sequence);
        s.cameraFromTarget.positionM =
            Eigen::Vector3d(msg.position_m[0], msg.position_m[1], msg.position_m[2]);
        s.cameraFromTarget.orientation =
            Eigen::Quaterniond(msg.orientation_wxyz[0], msg.orientation_wxyz[1],
                               msg.orientation_wxyz[2], msg.orientation_wxyz[3])
                .normalized();
        s.flags = static_cast<uint32_t>(msg.flags);
        s.covarianceValid = msg.covariance_valid;
        for (int k = 0; k < 36; ++k) s.covariance(k / 6, k % 6) = msg.covariance[k];
        if (samples.empty() && o.targetId < 0)
          label = fmt::format("target {} over LCM", msg.target_id);
        samples.push_back(s);
      });
  if (rc < 0) {
    std::fprintf(stderr, "edgetrack extrinsics: cannot subscribe to %s\n", o.channel.c_str());
    return kExitRuntime;
  }
  std::printf("waiting for %d poses of camera %d on %s (%s)\n", o.frames, o.cameraId,
              o.channel.c_str(), url.c_str());
  std::fflush(stdout);
  const int64_t start = monotonicUtime();
  while (static_cast<int>(samples.size()) < o.frames &&
         monotonicUtime() - start < static_cast<int64_t>(o.timeoutS * 1e6)) {
    const int r = bus->handleTimeout(100);
    if (r < 0 && r != -EINTR) {
      std::fprintf(stderr, "edgetrack extrinsics: LCM receive failed\n");
      return kExitRuntime;
    }
  }
  if (static_cast<int>(samples.size()) < o.frames) {
    std::fprintf(stderr, "edgetrack extrinsics: %zu of %d poses within %g s\n", samples.size(),
                 o.frames, o.timeoutS);
  }
  return kExitOk;
}

int runReference(const ReferenceCliOptions& o) {
  std::string error;
  Pose worldFromTarget;
  Matrix6d targetCovariance;
  if (!targetPoseOf(o, worldFromTarget, targetCovariance, &error)) {
    std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
    return o.targetPoseFile.empty() ? kExitUsage : kExitConfig;
  }
  if (o.lcm == !o.images.empty()) {
    std::fprintf(stderr, "edgetrack extrinsics: give exactly one of --images and --lcm\n");
    return kExitUsage;
  }
  std::vector<PoseSample> samples;
  std::string label;
  const int rc = o.lcm ? samplesFromLcm(o, samples, label) : samplesFromImages(o, samples, label);
  if (rc != kExitOk) return rc;
  ReferenceOptions ro;
  ro.minFrames = o.minFrames;
  ro.maxSpreadM = o.maxSpreadMm * 1e-3;
  ro.maxSpreadRad = o.maxSpreadDeg * kDeg;
  const auto result =
      estimateReferenceExtrinsics(worldFromTarget, targetCovariance, samples, ro, &error);
  if (!result) {
    std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
    return kExitDataError;
  }
  const PoseAverage& a = result->cameraFromTarget;
  std::printf("%d frames of the %s\n", a.count, label.c_str());
  std::printf(
      "  spread (std): position %.4f %.4f %.4f mm (x y z, camera frame), angle %.5f degree; "
      "largest %.4f mm, %.5f degree; halves apart %.4f mm, %.5f degree\n",
      a.positionStdM.x() * 1e3, a.positionStdM.y() * 1e3, a.positionStdM.z() * 1e3,
      a.angleSpreadRad / kDeg, a.maxPositionDeviationM * 1e3, a.maxAngleDeviationRad / kDeg,
      a.driftPositionM * 1e3, a.driftAngleRad / kDeg);
  if (result->framesWithCovariance < a.count)
    std::printf("  %d of %d frames came with a covariance\n", result->framesWithCovariance,
                a.count);
  printPose(fmt::format("camera {} in the world", o.cameraId).c_str(), result->worldFromCamera);
  if (o.outPath.empty()) return kExitOk;
  Extrinsics e;
  e.cameraId = o.cameraId;
  e.worldFromCamera = result->worldFromCamera.pose;
  e.covariance = result->worldFromCamera.covariance;
  e.date = utcNow();
  e.method =
      !o.method.empty()
          ? o.method
          : fmt::format("reference target: {}, {} frames, edgetrack extrinsics", label, a.count);
  if (!saveExtrinsicsFile(o.outPath, e, &error)) {
    std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
    return kExitRuntime;
  }
  std::printf("wrote %s\n", o.outPath.c_str());
  return kExitOk;
}

int runJoint(const JointCliOptions& o) {
  std::string error;
  const auto board = BoardSpec::parse(o.board, &error);
  if (!board) {
    std::fprintf(stderr, "edgetrack extrinsics: --board %s: %s\n", o.board.c_str(), error.c_str());
    return kExitUsage;
  }
  std::vector<int> ids;
  std::vector<CameraModel> cameras;
  for (const std::string& spec : o.cameras) {
    const auto eq = spec.find('=');
    int id = -1;
    if (eq != std::string::npos && eq > 0) {
      char* end = nullptr;
      const long v = std::strtol(spec.c_str(), &end, 10);
      if (end == spec.c_str() + eq && v >= 0 && v <= 0x7fffffff) id = static_cast<int>(v);
    }
    if (id < 0 || std::find(ids.begin(), ids.end(), id) != ids.end()) {
      std::fprintf(stderr,
                   "edgetrack extrinsics: --camera %s: give ID=CALIBRATION.yaml, each id once\n",
                   spec.c_str());
      return kExitUsage;
    }
    const auto camera = loadCameraFile(spec.substr(eq + 1), &error);
    if (!camera) {
      std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
      return kExitConfig;
    }
    ids.push_back(id);
    cameras.push_back(*camera);
  }
  if (ids.size() < 2) {
    std::fprintf(stderr, "edgetrack extrinsics: joint needs two --camera or more\n");
    return kExitUsage;
  }
  JointOptions jo;
  jo.robustLossPx = o.robustPx;
  jo.outlierFactor = o.outlierFactor;
  jo.maxFrameRmsPx = o.maxFrameRmsPx;
  const int refId = o.referenceId >= 0 ? o.referenceId : ids.front();
  const auto refAt = std::find(ids.begin(), ids.end(), refId);
  if (refAt == ids.end()) {
    std::fprintf(stderr, "edgetrack extrinsics: --reference %d is not one of the cameras\n", refId);
    return kExitUsage;
  }
  jo.referenceCamera = static_cast<int>(refAt - ids.begin());
  std::optional<Extrinsics> anchor;
  if (!o.anchorPath.empty()) {
    anchor = loadExtrinsicsFile(o.anchorPath, &error);
    if (!anchor) {
      std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
      return kExitConfig;
    }
  }

  // DIR/cam<ID>/<frame>.<ext>: frames matched across cameras by file name without extension.
  std::map<std::string, std::vector<std::string>> frames;  // frame -> file per camera ("")
  for (std::size_t c = 0; c < ids.size(); ++c) {
    const std::filesystem::path dir =
        std::filesystem::path(o.imagesDir) / fmt::format("cam{}", ids[c]);
    std::vector<std::string> files;
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) {
      std::fprintf(stderr, "edgetrack extrinsics: %s: no such folder (images go in DIR/cam<ID>/)\n",
                   dir.c_str());
      return kExitDataError;
    }
    if (!imageFiles({dir.string()}, files, &error)) {
      std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
      return kExitDataError;
    }
    for (const std::string& f : files) {
      auto& row = frames[std::filesystem::path(f).stem().string()];
      row.resize(ids.size());
      row[c] = f;
    }
  }
  std::vector<std::string> frameNames;
  for (const auto& [name, row] : frames) frameNames.push_back(name);
  const auto jpeg = MjpegDecoder::create(&error);
  if (!jpeg) {
    std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
    return kExitRuntime;
  }
  std::vector<std::unique_ptr<CheckerboardTracker>> trackers;
  for (std::size_t c = 0; c < ids.size(); ++c) {
    trackers.push_back(CheckerboardTracker::create(static_cast<uint16_t>(c), *board,
                                                   CheckerboardOptions{}, &error));
    if (!trackers.back()) {
      std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
      return kExitUsage;
    }
  }
  std::vector<BoardSighting> sightings;
  std::vector<int> seen(ids.size(), 0);
  for (std::size_t f = 0; f < frameNames.size(); ++f) {
    const auto& row = frames[frameNames[f]];
    for (std::size_t c = 0; c < ids.size(); ++c) {
      if (row[c].empty()) continue;
      const cv::Mat gray = readGrayImage(row[c], *jpeg, &error);
      if (gray.empty()) {
        std::fprintf(stderr, "edgetrack extrinsics: %s: %s\n", row[c].c_str(), error.c_str());
        return kExitDataError;
      }
      if (gray.cols != cameras[c].width || gray.rows != cameras[c].height) {
        std::fprintf(stderr,
                     "edgetrack extrinsics: %s: image is %dx%d but camera %d's calibration is "
                     "for %dx%d\n",
                     row[c].c_str(), gray.cols, gray.rows, ids[c], cameras[c].width,
                     cameras[c].height);
        return kExitDataError;
      }
      BoardSighting s;
      s.camera = static_cast<int>(c);
      s.frame = static_cast<int>(f);
      if (sightBoard(*trackers[c], gray, cameras[c], s)) {
        sightings.push_back(std::move(s));
        ++seen[c];
      }
    }
  }
  std::printf("%zu frames; the board (every corner, unambiguous) seen:", frameNames.size());
  for (std::size_t c = 0; c < ids.size(); ++c) std::printf(" camera %d %d", ids[c], seen[c]);
  std::printf("\n");
  const auto r = solveJointExtrinsics(cameras, *board, sightings,
                                      static_cast<int>(frameNames.size()), jo, &error);
  if (!r) {
    std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
    return kExitDataError;
  }
  std::printf("\n| frame | cameras | RMS px | worst camera px | used |\n|---|---|---|---|---|\n");
  for (std::size_t f = 0; f < frameNames.size(); ++f) {
    int n = 0;
    for (const BoardSighting& s : sightings) n += s.frame == static_cast<int>(f);
    const bool usable = !std::isnan(r->frameRmsPx[f]);
    std::printf("| %s | %d | %s | %s | %s |\n", frameNames[f].c_str(), n,
                usable ? fmt::format("{:.4f}", r->frameRmsPx[f]).c_str() : "-",
                usable ? fmt::format("{:.4f}", r->frameWorstSightingRmsPx[f]).c_str() : "-",
                !usable              ? "no (fewer than 2 cameras)"
                : r->frameOutlier[f] ? "outlier"
                                     : "yes");
  }
  std::printf("\n%d frames used, %d outlier frames dropped (limit %.3f px), RMS %.4f px\n\n",
              r->framesUsed, r->outlierFrames, r->outlierLimitPx, r->rmsPx);
  const std::string date = utcNow();
  for (std::size_t c = 0; c < ids.size(); ++c) {
    PoseWithCovariance world = r->referenceFromCamera[c];
    if (anchor) world = toWorld(*anchor, world.pose, world.covariance);
    std::printf("camera %d: RMS %.4f px over %d sightings; %s\n", ids[c], r->cameraRmsPx[c],
                r->cameraSightings[c],
                r->parent[c] < 0 ? "the reference"
                                 : fmt::format("chained from camera {} ({} frames together)",
                                               ids[r->parent[c]], r->sharedFrames[c])
                                       .c_str());
    printPose(anchor ? "  in the world" : fmt::format("  relative to camera {}", refId).c_str(),
              world);
    if (o.outDir.empty()) continue;
    Extrinsics e;
    e.cameraId = ids[c];
    e.worldFromCamera = world.pose;
    e.covariance = world.covariance;
    e.date = date;
    e.method = !o.method.empty()
                   ? o.method
                   : fmt::format("joint: board {}, {} cameras, {} frames, {}", o.board, ids.size(),
                                 r->framesUsed,
                                 anchor ? "anchored by " + o.anchorPath
                                        : fmt::format("camera {} as the world", refId));
    std::error_code ec;
    std::filesystem::create_directories(o.outDir, ec);
    const std::string path =
        (std::filesystem::path(o.outDir) / fmt::format("cam{}.yaml", ids[c])).string();
    if (!saveExtrinsicsFile(path, e, &error)) {
      std::fprintf(stderr, "edgetrack extrinsics: %s\n", error.c_str());
      return kExitRuntime;
    }
    std::printf("  wrote %s\n", path.c_str());
  }
  return kExitOk;
}

}  // namespace

CommandRunner addExtrinsicsCommand(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "extrinsics",
      "write a camera's extrinsics file (its pose in the world) from a target at a known world "
      "pose, or several cameras' at once from a board moved through their shared view");
  sub->require_subcommand(1);

  auto ro = std::make_shared<ReferenceCliOptions>();
  CLI::App* ref = sub->add_subcommand(
      "reference", "one camera, a target fixed at a known pose in the world: average N frames");
  ref->add_option("--camera", ro->cameraPath,
                  "the camera's calibration YAML (default: --config's calibration)");
  ref->add_option("--config", ro->configPath,
                  "a daemon configuration whose targets (board, tag, tagged object) to look for");
  ref->add_option("--target-id", ro->targetId,
                  "which target of --config (default: its first); with --lcm: only this target");
  ref->add_option("-b,--board", ro->board, "without --config: the board, COLSxROWS:METRES")
      ->capture_default_str();
  ref->add_option("--target-pose", ro->targetPose,
                  "the target's pose in the world: x y z (m) qw qx qy qz")
      ->expected(7);
  ref->add_option("--target-pose-file", ro->targetPoseFile,
                  "a TOML file: position_m = [x, y, z], orientation_wxyz = [w, x, y, z], optional "
                  "position_sigma_m, angle_sigma_deg");
  ref->add_option("-i,--images", ro->images, "image files or folders of images, one frame each");
  ref->add_flag("--lcm", ro->lcm, "take the frames from a running edgetrackd's pose channel");
  ref->add_option("--url", ro->url, "--lcm: the LCM URL (default: $LCM_DEFAULT_URL or ttl=0)");
  ref->add_option("--channel", ro->channel, "--lcm: the pose channel")->capture_default_str();
  ref->add_option("-n,--frames", ro->frames, "--lcm: poses to collect")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  ref->add_option("--timeout-s", ro->timeoutS, "--lcm: give up after this long")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));
  ref->add_option("--camera-id", ro->cameraId, "the camera's id (written; --lcm: filters)")
      ->capture_default_str();
  ref->add_option("--min-frames", ro->minFrames, "refuse fewer frames with the target")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  ref->add_option("--max-spread-mm", ro->maxSpreadMm,
                  "refuse a target whose position spreads more (std, or first vs second half)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  ref->add_option("--max-spread-deg", ro->maxSpreadDeg, "the same for its orientation")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  ref->add_option("-o,--out", ro->outPath, "the extrinsics YAML to write");
  ref->add_option("--method", ro->method, "the file's method text (default: what was done)");

  auto jo = std::make_shared<JointCliOptions>();
  CLI::App* joint = sub->add_subcommand(
      "joint",
      "several cameras, one board moved through their shared view: one least-squares over every "
      "camera and frame; images in DIR/cam<ID>/<frame>.png, frames matched by name");
  joint->add_option("-i,--images", jo->imagesDir, "the folder holding cam<ID>/ per camera")
      ->required();
  joint->add_option("--camera", jo->cameras, "ID=CALIBRATION.yaml, once per camera")->required();
  joint->add_option("-b,--board", jo->board, "the board, COLSxROWS:METRES")->capture_default_str();
  joint->add_option("--reference", jo->referenceId,
                    "the camera fixed as the world (default: the first --camera)");
  joint->add_option("--anchor", jo->anchorPath,
                    "the reference camera's extrinsics file: every result mapped through it");
  joint->add_option("--robust-px", jo->robustPx, "Huber loss scale")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  joint
      ->add_option("--outlier-factor", jo->outlierFactor,
                   "drop a frame when a camera's RMS exceeds this times the median")
      ->capture_default_str()
      ->check(CLI::Range(1.5, 1000.0));
  joint
      ->add_option("--max-frame-rms-px", jo->maxFrameRmsPx,
                   "a camera's RMS in a frame above this always drops the frame")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  joint->add_option("-o,--out-dir", jo->outDir, "write cam<ID>.yaml here for every camera");
  joint->add_option("--method", jo->method, "the files' method text (default: what was done)");

  return [ref, joint, ro, jo] {
    if (ref->parsed()) return runReference(*ro);
    if (joint->parsed()) return runJoint(*jo);
    return kExitUsage;
  };
}

}  // namespace edgetrack
