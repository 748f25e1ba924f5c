// SPDX-License-Identifier: Apache-2.0
// edgetrack pose: the prototype's "submit a picture, get a pose" as a command over image files.
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "apps/common/annotate.h"
#include "apps/common/config.h"
#include "apps/common/exit_codes.h"
#include "apps/common/image_file.h"
#include "apps/common/setup.h"
#include "apps/edgetrack/commands.h"
#include "tracker/board.h"
#include "tracker/camera_file.h"
#include "tracker/checkerboard_tracker.h"
#include "tracker/tracker.h"

namespace edgetrack {
namespace {

struct PoseOptions {
  std::string cameraPath;
  std::string configPath;
  std::vector<std::string> tags;  // FAMILY:ID:SIZE_M
  std::string board = "9x6:0.005";
  bool boardGiven = false;
  double maxReprojectionPx = 1.0;
  std::string annotateDir;  // empty: no annotated pictures
  std::vector<std::string> images;
};

// DIR/<name>.jpg for a JPEG input, DIR/<name>.png otherwise, what the tracker saw drawn on it.
bool writeAnnotated(const std::string& dir, const std::string& imagePath, const cv::Mat& gray,
                    const CameraModel& camera, const TrackResult& result,
                    const std::vector<AnnotationTarget>& targets, std::string* error) {
  const std::filesystem::path in(imagePath);
  std::string ext = in.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const bool jpeg = ext == ".jpg" || ext == ".jpeg";
  const std::filesystem::path out =
      std::filesystem::path(dir) / (in.stem().string() + (jpeg ? ".jpg" : ".png"));
  cv::Mat bgr;
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  annotateImage(bgr, 1.0, camera, result, targets);
  bool written = false;
  try {
    written = cv::imwrite(out.string(), bgr);
  } catch (const cv::Exception& e) {
    *error = fmt::format("{}: {}", out.string(), e.what());
    return false;
  }
  if (!written) *error = fmt::format("{}: cannot write", out.string());
  return written;
}

void printLine(const nlohmann::json& line) {
  std::fputs(line.dump().c_str(), stdout);
  std::fputc('\n', stdout);
}

void reportUnusable(const std::string& path, const std::string& why) {
  std::fprintf(stderr, "edgetrack pose: %s: %s\n", path.c_str(), why.c_str());
  printLine({{"image", path}, {"found", false}, {"error", why}});
}

const char* kindName(TargetKind kind) {
  switch (kind) {
    case TargetKind::kCheckerboard:
      return "checkerboard";
    case TargetKind::kAprilTag:
      return "apriltag";
    case TargetKind::kTagBundle:
      return "tag_bundle";
  }
  return "unknown";
}

// The targets to look for: a daemon configuration's, --tag's, or the one --board.
bool targetsOf(const PoseOptions& o, DaemonConfig& config, std::string* error) {
  if (!o.configPath.empty()) {
    auto loaded = loadConfig(o.configPath, error);
    if (!loaded) return false;
    config = std::move(*loaded);
    return true;
  }
  config.path = "edgetrack pose";
  if (o.tags.empty()) {
    const auto board = BoardSpec::parse(o.board, error);
    if (!board) {
      *error = fmt::format("--board {}: {}", o.board, *error);
      return false;
    }
    if (!o.boardGiven) {
      // A wrong board is found nowhere, silently: say what is looked for.
      std::fprintf(stderr,
                   "edgetrack pose: no --board given: looking for %dx%d inner corners of %g mm "
                   "squares (give --board COLSxROWS:METRES for another board)\n",
                   board->innerCornersX, board->innerCornersY, board->squareSizeM * 1e3);
    }
    TargetConfig t;
    t.innerCornersX = board->innerCornersX;
    t.innerCornersY = board->innerCornersY;
    t.squareSizeM = board->squareSizeM;
    config.targets.push_back(t);
    return true;
  }
  for (const std::string& spec : o.tags) {
    // FAMILY:ID:SIZE_M, the target id being the tag id.
    const auto c1 = spec.find(':');
    const auto c2 = c1 == std::string::npos ? c1 : spec.find(':', c1 + 1);
    TargetConfig t;
    t.kind = "apriltag";
    const auto family =
        c2 == std::string::npos ? std::nullopt : tagFamilyFromName(spec.substr(0, c1));
    if (!family) {
      *error = fmt::format("--tag {}: give FAMILY:ID:SIZE_M, e.g. tag36h11:0:0.05", spec);
      return false;
    }
    t.family = *family;
    // Digits only, range-checked before narrowing: "" or 2^32 must not become tag 0.
    const char* idBegin = spec.data() + c1 + 1;
    const char* idEnd = spec.data() + c2;
    int64_t id = -1;
    const auto [idStop, ec] = std::from_chars(idBegin, idEnd, id);
    if (idBegin == idEnd || ec != std::errc() || idStop != idEnd || id < 0 ||
        id >= tagFamilyIdCount(t.family)) {
      *error = fmt::format("--tag {}: the id must be a number in 0..{} ({})", spec,
                           tagFamilyIdCount(t.family) - 1, tagFamilyName(t.family));
      return false;
    }
    t.tagId = static_cast<int>(id);
    char* end = nullptr;
    t.tagSizeM = std::strtod(spec.c_str() + c2 + 1, &end);
    if (*end != '\0' || !(t.tagSizeM > 0)) {
      *error = fmt::format("--tag {}: the size must be metres > 0", spec);
      return false;
    }
    t.id = static_cast<uint16_t>(t.tagId);
    t.paperM = t.tagSizeM * tagFamilyPrintedRatio(t.family);
    config.targets.push_back(t);
  }
  return true;
}

int runPose(const PoseOptions& o) {
  std::string error;
  DaemonConfig config;
  if (!targetsOf(o, config, &error)) {
    std::fprintf(stderr, "edgetrack pose: %s\n", error.c_str());
    return o.configPath.empty() ? kExitUsage : kExitConfig;
  }
  // --camera, else the configuration's calibration, else (sim) its exact synthetic camera.
  std::string cameraPath = o.cameraPath.empty() ? config.calibrationPath : o.cameraPath;
  std::optional<CameraModel> camera;
  if (!cameraPath.empty()) {
    camera = loadCameraFile(cameraPath, &error);
  } else if (!o.configPath.empty() && config.source == SourceKind::kSim) {
    camera = simCamera(config.sim);
  } else {
    error = "--camera FILE is required (or --config with a calibration)";
  }
  if (!camera) {
    std::fprintf(stderr, "edgetrack pose: %s\n", error.c_str());
    return kExitConfig;
  }
  config.maxReprojectionPx = o.maxReprojectionPx;
  std::vector<std::unique_ptr<TargetTracker>> targets;
  std::vector<std::shared_ptr<AprilTagDetector>> detectors;
  std::unique_ptr<Tracker> tracker;
  if (makeTargetTrackers(config, targets, detectors, &error, /*stillImages=*/true)) {
    tracker = Tracker::create(*camera, std::move(targets), &error);
  }
  if (!tracker) {
    std::fprintf(stderr, "edgetrack pose: %s\n", error.c_str());
    return kExitUsage;
  }
  const bool several = config.targets.size() > 1 || config.targets[0].kind != "checkerboard";

  const auto jpeg = MjpegDecoder::create(&error);
  if (!jpeg) {
    std::fprintf(stderr, "edgetrack pose: %s\n", error.c_str());
    return kExitRuntime;
  }

  std::vector<AnnotationTarget> drawn;
  if (!o.annotateDir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.annotateDir, ec);
    if (ec || !std::filesystem::is_directory(o.annotateDir)) {
      std::fprintf(stderr, "edgetrack pose: --annotate %s: %s\n", o.annotateDir.c_str(),
                   ec ? ec.message().c_str() : "not a folder");
      return kExitCantCreate;
    }
    drawn = annotationTargets(config);
  }

  int exitCode = kExitOk;
  TrackResult result;
  for (const std::string& path : o.images) {
    std::string readError;
    const cv::Mat gray = readGrayImage(path, *jpeg, &readError);
    if (gray.empty()) {
      reportUnusable(path, readError);
      exitCode = kExitDataError;
      continue;
    }
    if (gray.cols != camera->width || gray.rows != camera->height) {
      const std::string why = fmt::format("image is {}x{} but the calibration is for {}x{}",
                                          gray.cols, gray.rows, camera->width, camera->height);
      reportUnusable(path, why);
      exitCode = kExitDataError;
      continue;
    }
    FrameView view;
    view.data = gray.data;
    view.width = gray.cols;
    view.height = gray.rows;
    view.strideBytes = static_cast<int>(gray.step[0]);
    view.sizeBytes = gray.step[0] * static_cast<std::size_t>(gray.rows);
    view.format = PixelFormat::kGray8;
    tracker->reset();  // unrelated pictures: nothing carries over
    tracker->process(view, result);
    if (!o.annotateDir.empty()) {
      std::string writeError;
      if (!writeAnnotated(o.annotateDir, path, gray, *camera, result, drawn, &writeError)) {
        std::fprintf(stderr, "edgetrack pose: --annotate: %s\n", writeError.c_str());
        exitCode = kExitCantCreate;
      }
    }
    for (uint32_t i = 0; i < result.count; ++i) {
      const TargetObservation& obs = result.targets[i];
      nlohmann::json line = {{"image", path}};
      if (several) {
        line["target_id"] = obs.targetId;
        line["kind"] = kindName(obs.kind);
      }
      line["found"] = obs.found;
      if (!obs.found) {
        printLine(line);
        continue;
      }
      const Eigen::Quaterniond q = obs.pose.orientation.normalized();
      const double sign = q.w() < 0 ? -1.0 : 1.0;  // one hemisphere, w >= 0
      const Eigen::Vector3d& p = obs.pose.positionM;
      line["position_m"] = {p.x(), p.y(), p.z()};
      line["orientation_wxyz"] = {sign * q.w(), sign * q.x(), sign * q.y(), sign * q.z()};
      line["reprojection_px"] = obs.reprojectionErrorPx;
      line["corners"] = obs.cornerCount;
      if (obs.kind != TargetKind::kCheckerboard) {
        line["tag_ids"] = std::vector<int>(obs.tagIds.begin(), obs.tagIds.begin() + obs.tagCount);
        line["ambiguity"] = obs.ambiguity;
      }
      printLine(line);
    }
  }
  std::fflush(stdout);
  return exitCode;
}

}  // namespace

CommandRunner addPoseCommand(CLI::App& app) {
  auto options = std::make_shared<PoseOptions>();
  CLI::App* sub = app.add_subcommand(
      "pose",
      "print the pose of each target (a checkerboard by default) in each image, one JSON object "
      "per line");
  sub->add_option("--camera", options->cameraPath,
                  "camera calibration YAML (OpenCV's or ROS's layout); default: --config's");
  sub->add_option(
      "--config", options->configPath,
      "a daemon configuration: look for all its targets (boards, tags, tagged objects)");
  sub->add_option("--tag", options->tags, "an AprilTag to look for, FAMILY:ID:SIZE_M (repeatable)");
  CLI::Option* board =
      sub->add_option("--board", options->board, "inner corners and square size: COLSxROWS:METRES")
          ->capture_default_str();
  sub->add_option("--max-reprojection-px", options->maxReprojectionPx,
                  "report not found above this RMS reprojection error")
      ->capture_default_str();
  sub->add_option("--annotate", options->annotateDir,
                  "write DIR/<image name>.png (.jpg for JPEG inputs) with the corners, axes, tag "
                  "outlines and a caption (or why not found) drawn on each image");
  sub->add_option("images", options->images, "image files")->required();
  return [options, board] {
    options->boardGiven = board->count() > 0;
    return runPose(*options);
  };
}

}  // namespace edgetrack
