// SPDX-License-Identifier: Apache-2.0
// edgetrack pose: the prototype's "submit a picture, get a pose" as a command over image files.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "apps/common/exit_codes.h"
#include "apps/edgetrack/commands.h"
#include "tracker/board.h"
#include "tracker/camera_file.h"
#include "tracker/checkerboard_tracker.h"

namespace edgetrack {
namespace {

struct PoseOptions {
  std::string cameraPath;
  std::string board = "9x6:0.005";
  double maxReprojectionPx = 1.0;
  std::vector<std::string> images;
};

// Reads an image as 8-bit grey. OpenCV's imread returns an empty Mat for anything it cannot
// decode (missing, unreadable, truncated, not an image); that becomes a message, never a crash.
cv::Mat readGray(const std::string& path, std::string* error) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    *error = "no such file";
    return {};
  }
  if (std::filesystem::is_directory(path, ec)) {
    *error = "is a directory";
    return {};
  }
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    *error = fmt::format("cannot decode: {}", e.what());
    return {};
  }
  if (image.empty()) *error = "cannot read or decode as an image";
  return image;
}

void printLine(const nlohmann::json& line) {
  std::fputs(line.dump().c_str(), stdout);
  std::fputc('\n', stdout);
}

void reportUnusable(const std::string& path, const std::string& why) {
  std::fprintf(stderr, "edgetrack pose: %s: %s\n", path.c_str(), why.c_str());
  printLine({{"image", path}, {"found", false}, {"error", why}});
}

int runPose(const PoseOptions& o) {
  std::string error;
  const auto camera = loadCameraFile(o.cameraPath, &error);
  if (!camera) {
    std::fprintf(stderr, "edgetrack pose: %s\n", error.c_str());
    return kExitConfig;
  }
  const auto board = BoardSpec::parse(o.board, &error);
  if (!board) {
    std::fprintf(stderr, "edgetrack pose: --board %s: %s\n", o.board.c_str(), error.c_str());
    return kExitUsage;
  }
  CheckerboardOptions options;
  options.maxReprojectionErrorPx = o.maxReprojectionPx;
  auto tracker = CheckerboardTracker::create(0, *board, options, &error);
  if (!tracker) {
    std::fprintf(stderr, "edgetrack pose: %s\n", error.c_str());
    return kExitUsage;
  }

  int exitCode = kExitOk;
  for (const std::string& path : o.images) {
    std::string readError;
    const cv::Mat gray = readGray(path, &readError);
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
    TargetObservation obs;
    tracker->process(gray, *camera, obs);
    if (!obs.found) {
      printLine({{"image", path}, {"found", false}});
      continue;
    }
    const Eigen::Quaterniond q = obs.pose.orientation.normalized();
    const double sign = q.w() < 0 ? -1.0 : 1.0;  // one hemisphere, w >= 0
    const Eigen::Vector3d& p = obs.pose.positionM;
    printLine({{"image", path},
               {"found", true},
               {"position_m", {p.x(), p.y(), p.z()}},
               {"orientation_wxyz", {sign * q.w(), sign * q.x(), sign * q.y(), sign * q.z()}},
               {"reprojection_px", obs.reprojectionErrorPx},
               {"corners", obs.cornerCount}});
  }
  std::fflush(stdout);
  return exitCode;
}

}  // namespace

CommandRunner addPoseCommand(CLI::App& app) {
  auto options = std::make_shared<PoseOptions>();
  CLI::App* sub = app.add_subcommand(
      "pose", "print the pose of a checkerboard in each image, one JSON object per line");
  sub->add_option("--camera", options->cameraPath, "camera calibration YAML (OpenCV's format)")
      ->required();
  sub->add_option("--board", options->board, "inner corners and square size: COLSxROWS:METRES")
      ->capture_default_str();
  sub->add_option("--max-reprojection-px", options->maxReprojectionPx,
                  "report not found above this RMS reprojection error")
      ->capture_default_str();
  sub->add_option("images", options->images, "image files")->required();
  return [options] { return runPose(*options); };
}

}  // namespace edgetrack
