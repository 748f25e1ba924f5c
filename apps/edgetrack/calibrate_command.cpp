// SPDX-License-Identifier: Apache-2.0
// edgetrack calibrate: Zhang's method (OpenCV) on board views, outlier views rejected, camera YAML.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "apps/common/exit_codes.h"
#include "apps/edgetrack/commands.h"
#include "apps/edgetrack/progress.h"
#include "testbed/preset.h"
#include "testbed/sweep_runner.h"
#include "tracker/board.h"
#include "tracker/camera_file.h"
#include "tracker/grid_refiner.h"

namespace edgetrack {
namespace {

using namespace testbed;

struct CalibrateOptions {
  std::string preset;
  std::string presetFile;
  std::string imagesDir;
  std::string profile;
  std::string boardText = "9x6:0.005";
  std::string outPath;
  bool ros = false;  ///< --out in ROS's camera_info layout
  std::string rosCameraName = "camera";
  std::string saveImagesDir;
  double outlierFactor = 3.0;
  int minViews = 8;
  bool freeK3 = false;
  bool gridRefine = true;
  bool check = false;
  bool progress = false;  ///< progress lines on stderr even when it is not a terminal
};

struct View {
  std::string name;
  cv::Mat gray;
  bool found = false;
  std::vector<cv::Point2f> corners;
  double errorPx = 0;
  bool rejected = false;
};

struct Fit {
  CameraModel camera;
  double rmsPx = 0;
};

cv::Matx33d cameraMatrix(const CameraModel& c) { return {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1}; }

// Zhang's method over the views in use; sets each one's RMS error.
bool calibrate(std::vector<View>& views, const BoardSpec& board, cv::Size size, bool freeK3,
               Fit& fit, std::string* error) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  std::vector<View*> used;
  for (View& v : views) {
    if (!v.found || v.rejected) continue;
    object.push_back(board.objectPoints());
    image.push_back(v.corners);
    used.push_back(&v);
  }
  cv::Mat k = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat d = cv::Mat::zeros(5, 1, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat intrinsicsStd, extrinsicsStd, perView;
  const int flags = freeK3 ? 0 : cv::CALIB_FIX_K3;
  try {
    fit.rmsPx = cv::calibrateCamera(
        object, image, size, k, d, rvecs, tvecs, intrinsicsStd, extrinsicsStd, perView, flags,
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12));
  } catch (const cv::Exception& e) {
    *error = fmt::format("calibrateCamera failed: {}", e.what());
    return false;
  }
  for (std::size_t i = 0; i < used.size(); ++i)
    used[i]->errorPx = perView.at<double>(static_cast<int>(i));
  fit.camera.width = size.width;
  fit.camera.height = size.height;
  fit.camera.fx = k.at<double>(0, 0);
  fit.camera.fy = k.at<double>(1, 1);
  fit.camera.cx = k.at<double>(0, 2);
  fit.camera.cy = k.at<double>(1, 2);
  for (int i = 0; i < 5; ++i) fit.camera.distortion[static_cast<std::size_t>(i)] = d.at<double>(i);
  return true;
}

// Largest distance over the image between where the true and the estimated camera put the same
// ray: one figure for how well intrinsics and distortion were recovered together.
double mappingErrorPx(const CameraModel& truth, const CameraModel& est) {
  std::vector<cv::Point2d> pixels, rays;
  for (int j = 0; j <= 18; ++j) {
    for (int i = 0; i <= 32; ++i) {
      pixels.emplace_back(i * (truth.width - 1) / 32.0, j * (truth.height - 1) / 18.0);
    }
  }
  const cv::Matx<double, 5, 1> dt(truth.distortion.data());
  const cv::Matx<double, 5, 1> de(est.distortion.data());
  cv::undistortPoints(
      pixels, rays, cameraMatrix(truth), dt, cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
  std::vector<cv::Point3d> points;
  for (const auto& r : rays) points.emplace_back(r.x, r.y, 1.0);
  std::vector<cv::Point2d> back;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cameraMatrix(est), de, back);
  double worst = 0;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    worst = std::max(worst, std::hypot(back[i].x - pixels[i].x, back[i].y - pixels[i].y));
  }
  return worst;
}

int loadImages(const std::string& dir, bool progress, std::vector<View>& views) {
  std::error_code ec;
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".pgm") {
      files.push_back(e.path());
    }
  }
  if (ec) {
    std::fprintf(stderr, "edgetrack calibrate: %s: %s\n", dir.c_str(), ec.message().c_str());
    return kExitDataError;
  }
  std::sort(files.begin(), files.end());
  ProgressLine line("calibrate", "images loaded", static_cast<long>(files.size()), progress);
  for (const auto& f : files) {
    View v;
    v.name = f.filename().string();
    v.gray = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
    if (v.gray.empty()) {
      std::fprintf(stderr, "edgetrack calibrate: %s: not a readable image\n", f.c_str());
      return kExitDataError;
    }
    if (!views.empty() && v.gray.size() != views.front().gray.size()) {
      std::fprintf(stderr,
                   "edgetrack calibrate: %s is %dx%d but %s is %dx%d: all views must come from one "
                   "camera at one resolution\n",
                   v.name.c_str(), v.gray.cols, v.gray.rows, views.front().name.c_str(),
                   views.front().gray.cols, views.front().gray.rows);
      return kExitDataError;
    }
    views.push_back(std::move(v));
    line.update(static_cast<long>(views.size()));
  }
  if (views.empty()) {
    std::fprintf(stderr, "edgetrack calibrate: %s holds no images (png, jpg, bmp, pgm)\n",
                 dir.c_str());
    return kExitDataError;
  }
  return kExitOk;
}

int runCalibrate(const CalibrateOptions& o) {
  const int sources = !o.preset.empty() + !o.presetFile.empty() + !o.imagesDir.empty();
  if (sources != 1) {
    std::fprintf(stderr,
                 "edgetrack calibrate: give exactly one of --preset, --preset-file or "
                 "--images\n");
    return kExitUsage;
  }
  std::string error;
  std::vector<View> views;
  std::optional<CameraModel> truth;
  std::optional<BoardSpec> board;
  if (!o.imagesDir.empty()) {
    board = BoardSpec::parse(o.boardText, &error);
    if (!board) {
      std::fprintf(stderr, "edgetrack calibrate: --board: %s\n", error.c_str());
      return kExitUsage;
    }
    if (const int rc = loadImages(o.imagesDir, o.progress, views); rc != kExitOk) return rc;
  } else {
    auto preset =
        o.preset.empty() ? loadPresetFile(o.presetFile, &error) : builtinPreset(o.preset, &error);
    if (!preset) {
      std::fprintf(stderr, "edgetrack calibrate: %s\n", error.c_str());
      return kExitConfig;
    }
    if (!o.profile.empty()) {
      preset->profile = o.profile;
      preset->realism = realismProfile(o.profile);
    }
    auto worker = SampleWorker::create(*preset, &error);
    if (!worker) {
      std::fprintf(stderr, "edgetrack calibrate: %s\n", error.c_str());
      return kExitRuntime;
    }
    board = worker->board();
    truth = worker->camera();
    const CameraModel& c = *truth;
    const std::vector<Sample> samples = expandPreset(*preset, c, *board);
    ProgressLine line("calibrate", "views rendered", static_cast<long>(samples.size()), o.progress);
    for (const Sample& s : samples) {
      if (worker->render(s) != 0) {
        std::fprintf(stderr, "edgetrack calibrate: rendering view %u failed: %s\n", s.index,
                     worker->lastError());
        return kExitRuntime;
      }
      View v;
      v.name = fmt::format("view_{:03d}.png", s.index);
      v.gray =
          cv::Mat(c.height, c.width, CV_8UC1, const_cast<uint8_t*>(worker->image().data())).clone();
      views.push_back(std::move(v));
      line.update(static_cast<long>(views.size()));
    }
  }
  if (!o.saveImagesDir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.saveImagesDir, ec);
    for (const View& v : views) {
      if (ec || !cv::imwrite((std::filesystem::path(o.saveImagesDir) / v.name).string(), v.gray)) {
        std::fprintf(stderr, "edgetrack calibrate: cannot write images to %s\n",
                     o.saveImagesDir.c_str());
        return kExitRuntime;
      }
    }
  }
  const cv::Size pattern(board->innerCornersX, board->innerCornersY);
  const cv::Size size = views.front().gray.size();
  int found = 0;
  ProgressLine searched("calibrate", "views searched for the board",
                        static_cast<long>(views.size()), o.progress);
  long done = 0;
  for (View& v : views) {
    searched.update(done++);
    v.found = cv::findChessboardCorners(
        v.gray, pattern, v.corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (!v.found) continue;
    ++found;
    // Half window from the corner spacing, as the tracker does.
    double spacing = 1e9;
    for (int j = 0; j < pattern.height; ++j) {
      for (int i = 0; i + 1 < pattern.width; ++i) {
        const auto& a = v.corners[static_cast<std::size_t>(j * pattern.width + i)];
        const auto& b = v.corners[static_cast<std::size_t>(j * pattern.width + i + 1)];
        spacing = std::min(spacing, static_cast<double>(std::hypot(a.x - b.x, a.y - b.y)));
      }
    }
    const int half = std::clamp(static_cast<int>(0.4 * spacing), 2, 11);
    cv::cornerSubPix(v.gray, v.corners, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-4));
  }
  searched.update(done);
  std::printf("%d of %zu views show the board (%dx%d inner corners)\n", found, views.size(),
              pattern.width, pattern.height);
  if (found == 0) {
    std::fprintf(stderr, "edgetrack calibrate: the board (%s) was found in none of the %zu views\n",
                 o.boardText.c_str(), views.size());
    return kExitDataError;
  }
  if (found < o.minViews) {
    std::fprintf(stderr,
                 "edgetrack calibrate: only %d views show the board; at least %d are needed "
                 "(varied tilts, all over the frame)\n",
                 found, o.minViews);
    return kExitDataError;
  }
  Fit fit;
  if (!calibrate(views, *board, size, o.freeK3, fit, &error)) {
    std::fprintf(stderr, "edgetrack calibrate: %s\n", error.c_str());
    return kExitRuntime;
  }
  std::printf("first fit (cornerSubPix corners): RMS %.4f px\n", fit.rmsPx);
  if (o.gridRefine) {
    // The grid refiner fits whole grid lines (in the undistorted image, hence the first fit's
    // camera): an order of magnitude more precise than corner windows on these images.
    GridRefiner refiner(pattern.width, pattern.height);
    int refined = 0;
    for (View& v : views) {
      if (v.found && refiner.refine(v.gray, fit.camera, v.corners)) ++refined;
    }
    if (!calibrate(views, *board, size, o.freeK3, fit, &error)) {
      std::fprintf(stderr, "edgetrack calibrate: %s\n", error.c_str());
      return kExitRuntime;
    }
    std::printf("grid-refined corners in %d views: RMS %.4f px\n", refined, fit.rmsPx);
  }
  // Outlier views: a view whose error is far above the others' (a misdetection, a blurred frame)
  // pulls every intrinsic; drop it and fit again, until none stands out.
  for (int round = 0; round < 5; ++round) {
    std::vector<double> errors;
    for (const View& v : views) {
      if (v.found && !v.rejected) errors.push_back(v.errorPx);
    }
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    const double median = errors[errors.size() / 2];
    const double limit = std::max(o.outlierFactor * median, 0.01);
    int rejected = 0;
    for (View& v : views) {
      if (v.found && !v.rejected && v.errorPx > limit) {
        v.rejected = true;
        ++rejected;
        std::printf("rejected %s: RMS %.4f px > %.4f px (%.1f x the median %.4f px)\n",
                    v.name.c_str(), v.errorPx, limit, o.outlierFactor, median);
      }
    }
    if (rejected == 0) break;
    if (static_cast<int>(errors.size()) - rejected < o.minViews) {
      std::fprintf(stderr, "edgetrack calibrate: fewer than %d consistent views remain\n",
                   o.minViews);
      return kExitDataError;
    }
    if (!calibrate(views, *board, size, o.freeK3, fit, &error)) {
      std::fprintf(stderr, "edgetrack calibrate: %s\n", error.c_str());
      return kExitRuntime;
    }
  }
  std::printf("\n| view | board | RMS px | used |\n|---|---|---|---|\n");
  int used = 0;
  for (const View& v : views) {
    used += v.found && !v.rejected;
    std::printf("| %s | %s | %s | %s |\n", v.name.c_str(), v.found ? "found" : "not found",
                v.found ? fmt::format("{:.4f}", v.errorPx).c_str() : "-",
                !v.found     ? "-"
                : v.rejected ? "rejected"
                             : "yes");
  }
  const CameraModel& c = fit.camera;
  std::printf(
      "\nfrom %d views: RMS %.4f px; fx %.4f fy %.4f cx %.4f cy %.4f; k1 %.6f k2 %.6f p1 "
      "%.6f p2 %.6f k3 %.6f%s\n",
      used, fit.rmsPx, c.fx, c.fy, c.cx, c.cy, c.distortion[0], c.distortion[1], c.distortion[2],
      c.distortion[3], c.distortion[4], o.freeK3 ? "" : " (fixed)");
  if (!o.outPath.empty()) {
    const bool saved = o.ros ? saveRosCameraFile(o.outPath, c, o.rosCameraName, &error)
                             : saveCameraFile(o.outPath, c, fit.rmsPx, &error);
    if (!saved) {
      std::fprintf(stderr, "edgetrack calibrate: %s\n", error.c_str());
      return kExitRuntime;
    }
    std::printf("wrote %s\n", o.outPath.c_str());
  }
  if (!truth) return kExitOk;
  const CameraModel& t = *truth;
  struct Check {
    std::string what, measured;
    bool met;
  };
  const double mapping = mappingErrorPx(t, c);
  const std::vector<Check> checks = {
      {"fx within 0.1 %", fmt::format("{:+.4f} %", 100 * (c.fx - t.fx) / t.fx),
       std::abs(c.fx - t.fx) <= 1e-3 * t.fx},
      {"fy within 0.1 %", fmt::format("{:+.4f} %", 100 * (c.fy - t.fy) / t.fy),
       std::abs(c.fy - t.fy) <= 1e-3 * t.fy},
      {"cx within 0.5 px", fmt::format("{:+.4f} px", c.cx - t.cx), std::abs(c.cx - t.cx) <= 0.5},
      {"cy within 0.5 px", fmt::format("{:+.4f} px", c.cy - t.cy), std::abs(c.cy - t.cy) <= 0.5},
      {"RMS reprojection <= 0.05 px", fmt::format("{:.4f} px", fit.rmsPx), fit.rmsPx <= 0.05},
      {"distortion recovered: true and estimated camera agree within 0.5 px over the image",
       fmt::format("worst {:.4f} px (k1 {:+.5f} k2 {:+.5f} p1 {:+.6f} p2 {:+.6f} k3 {:+.5f}, true "
                   "{:+.5f} {:+.5f} {:+.6f} {:+.6f} {:+.5f})",
                   mapping, c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3],
                   c.distortion[4], t.distortion[0], t.distortion[1], t.distortion[2],
                   t.distortion[3], t.distortion[4]),
       mapping <= 0.5},
  };
  bool all = true;
  std::printf("\nagainst the renderer's exact camera:\n");
  for (const Check& k : checks) {
    std::printf("%s %s: %s\n", k.met ? "met   " : "MISSED", k.what.c_str(), k.measured.c_str());
    all = all && k.met;
  }
  if (o.check && !all) {
    std::fprintf(stderr, "edgetrack calibrate: a calibration target was missed\n");
    return kExitRuntime;
  }
  return kExitOk;
}

}  // namespace

CommandRunner addCalibrateCommand(CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* sub = app.add_subcommand(
      "calibrate",
      "calibrate the camera from board views (Zhang's method), reject outlier views, "
      "write the camera YAML that edgetrackd and `edgetrack pose` read");
  sub->add_option("-p,--preset", o->preset,
                  "render the views of a built-in preset (calibration), truth known");
  sub->add_option("-f,--preset-file", o->presetFile, "render the views of a preset file");
  sub->add_option("-i,--images", o->imagesDir, "a folder of images (png, jpg, bmp, pgm)");
  sub->add_option("--profile", o->profile, "preset views: override the profile")
      ->check(CLI::IsMember({"clean", "realistic"}));
  sub->add_option("-b,--board", o->boardText, "--images: the board, inner corners and square size")
      ->capture_default_str();
  sub->add_option("-o,--out", o->outPath, "the camera YAML to write");
  sub->add_flag("--ros", o->ros, "write --out in ROS's camera_info layout (default: OpenCV's)");
  sub->add_option("--ros-camera-name", o->rosCameraName, "--ros: its camera_name")
      ->capture_default_str();
  sub->add_option("--save-images", o->saveImagesDir, "also write the views as PNG files here");
  sub->add_option("--outlier-factor", o->outlierFactor,
                  "reject views whose RMS error exceeds this many times the median")
      ->capture_default_str()
      ->check(CLI::Range(1.5, 100.0));
  sub->add_option("--min-views", o->minViews, "fewest usable views")
      ->capture_default_str()
      ->check(CLI::Range(3, 1000));
  sub->add_flag("--free-k3", o->freeK3, "estimate k3 too (default: fixed at 0)");
  sub->add_flag("!--no-grid-refine", o->gridRefine,
                "use cornerSubPix corners only (default: refine by fitting the grid lines)");
  sub->add_flag("--check", o->check,
                "preset views: exit 1 unless the calibration meets the test bed's targets");
  sub->add_flag("--progress", o->progress,
                "progress lines on stderr every second even when it is not a terminal");
  return [o] { return runCalibrate(*o); };
}

}  // namespace edgetrack
