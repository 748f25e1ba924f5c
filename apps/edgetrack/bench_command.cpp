// SPDX-License-Identifier: Apache-2.0
// edgetrack bench: per-frame cost of each checkerboard method on the same 1080p frames, one run.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "apps/common/alloc_counter.h"
#include "apps/common/bench_frames.h"
#include "apps/common/exit_codes.h"
#include "apps/edgetrack/commands.h"
#include "tracker/checkerboard_tracker.h"

namespace edgetrack {
namespace {

struct BenchOptions {
  double seconds = 2.0;  // per method and frame kind, at least
  int frames = 24;       // frames in the moving-board loop
  bool json = false;
  int noisyFrames = 8;  // noisy far frames for the bounded search; 0 skips them
};

struct Figures {
  std::string method;
  std::string frames;  // "board" or "empty"
  long runs = 0;
  double meanMs = 0, p50Ms = 0, p99Ms = 0, maxMs = 0;
  double allocationsPerFrame = 0;
  double foundRate = 0;
  double ratioToPrototype = 0;
};

using Method = std::function<bool(const cv::Mat&)>;

Figures measure(const std::string& name, const std::string& kind,
                const std::vector<cv::Mat>& frames, const Method& method, double seconds) {
  // One untimed pass: first-call set-up (OpenCV's, ours) is not a per-frame cost.
  for (const cv::Mat& f : frames) method(f);
  std::vector<double> ms;
  long allocations = 0;
  long found = 0;
  const auto begin = std::chrono::steady_clock::now();
  std::size_t i = 0;
  while (ms.size() < frames.size() ||
         std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count() <
             seconds) {
    const cv::Mat& f = frames[i++ % frames.size()];
    AllocationCounter::start();
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = method(f);
    const auto t1 = std::chrono::steady_clock::now();
    allocations += AllocationCounter::stop();
    found += ok;
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  Figures out;
  out.method = name;
  out.frames = kind;
  out.runs = static_cast<long>(ms.size());
  double sum = 0;
  for (double m : ms) sum += m;
  out.meanMs = sum / ms.size();
  std::sort(ms.begin(), ms.end());
  const auto rank = [&](double p) {
    return ms[std::min(ms.size() - 1, static_cast<std::size_t>(p / 100.0 * ms.size()))];
  };
  out.p50Ms = rank(50);
  out.p99Ms = rank(99);
  out.maxMs = ms.back();
  out.allocationsPerFrame = static_cast<double>(allocations) / out.runs;
  out.foundRate = static_cast<double>(found) / out.runs;
  return out;
}

int runBench(const BenchOptions& o) {
  std::string error;
  const auto loop = renderBoardLoop(o.frames, &error);
  const auto empty = renderEmptyFrame(&error);
  if (loop.empty() || empty.empty()) {
    std::fprintf(stderr, "edgetrack bench: cannot render the frames: %s\n", error.c_str());
    return kExitRuntime;
  }
  std::vector<cv::Mat> board, none;
  for (const auto& im : loop) {
    board.emplace_back(im.height, im.width, CV_8UC1, const_cast<uint8_t*>(im.pixels.data()));
  }
  none.emplace_back(empty[0].height, empty[0].width, CV_8UC1,
                    const_cast<uint8_t*>(empty[0].pixels.data()));
  const CameraModel camera = CameraModel::fromVerticalFov(1920, 1080, 60);
  const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  std::vector<cv::Point3f> object;
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 9; ++i) object.emplace_back(i * 0.005f, j * 0.005f, 0.0f);
  }

  // (a) The research prototype's solver.
  const Method prototype = [&](const cv::Mat& gray) { return prototypeSolve(gray, camera); };
  // (b) OpenCV's newer sector-based detector.
  const Method sectorBased = [&](const cv::Mat& gray) {
    std::vector<cv::Point2f> corners;
    if (!cv::findChessboardCornersSB(gray, cv::Size(9, 6), corners)) return false;
    cv::Vec3d r, t;
    return cv::solvePnP(object, corners, k, cv::noArray(), r, t);
  };
  // (c) and (d): ours, with tracking off and on; (e) the daemon's bounded search.
  const auto ours = [&](bool tracking, double budgetMs = 0) {
    CheckerboardOptions options;
    options.trackingMode = tracking;
    options.searchBudgetMs = budgetMs;
    auto tracker = CheckerboardTracker::create(1, BoardSpec{9, 6, 0.005}, options, &error);
    auto shared = std::shared_ptr<CheckerboardTracker>(std::move(tracker));
    return Method([shared, &camera](const cv::Mat& gray) {
      TargetObservation obs;
      shared->process(gray, camera, obs);
      return obs.found;
    });
  };

  std::vector<Figures> rows;
  rows.push_back(measure("prototype", "board", board, prototype, o.seconds));
  rows.push_back(measure("findChessboardCornersSB", "board", board, sectorBased, o.seconds));
  rows.push_back(measure("ours, full search", "board", board, ours(false), o.seconds));
  rows.push_back(measure("ours, tracking", "board", board, ours(true), o.seconds));
  rows.push_back(measure("prototype", "empty", none, prototype, o.seconds));
  rows.push_back(measure("findChessboardCornersSB", "empty", none, sectorBased, o.seconds));
  rows.push_back(measure("ours, full search", "empty", none, ours(false), o.seconds));
  // The frames that stalled OpenCV's search for minutes (FACTS.md): the board at 0.95 m with
  // sensor noise of sigma 1 grey level. Only the bounded search is run on them: the others
  // cannot be stopped once started.
  std::vector<cv::Mat> noisy;
  if (o.noisyFrames > 0) {
    std::string noisyError;
    const auto far = renderBoardLoop(o.noisyFrames, &noisyError, 0.95);
    cv::RNG rng(1);
    for (const auto& im : far) {
      cv::Mat f(im.height, im.width, CV_8UC1, const_cast<uint8_t*>(im.pixels.data()));
      cv::Mat noise(f.size(), CV_16SC1);
      rng.fill(noise, cv::RNG::NORMAL, 0, 1.0);
      cv::Mat out;
      cv::add(f, noise, out, cv::noArray(), CV_8U);
      noisy.push_back(out);
    }
    rows.push_back(measure("ours, bounded 40 ms", "noisy", noisy, ours(true, 40), o.seconds));
  }
  for (Figures& f : rows) {
    if (f.frames == "noisy") continue;  // the prototype cannot be timed there
    const Figures& base = f.frames == "board" ? rows[0] : rows[4];
    f.ratioToPrototype = f.meanMs / base.meanMs;
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double peakRssMb = usage.ru_maxrss / 1024.0;

  if (o.json) {
    nlohmann::json j;
    j["frames"] = {{"width", 1920}, {"height", 1080}, {"board_frames", board.size()}};
    j["peak_rss_mb"] = peakRssMb;
    for (const Figures& f : rows) {
      j["results"].push_back({{"method", f.method},
                              {"frames", f.frames},
                              {"runs", f.runs},
                              {"mean_ms", f.meanMs},
                              {"p50_ms", f.p50Ms},
                              {"p99_ms", f.p99Ms},
                              {"max_ms", f.maxMs},
                              {"allocations_per_frame", f.allocationsPerFrame},
                              {"found_rate", f.foundRate},
                              {"ratio_to_prototype", f.ratioToPrototype}});
    }
    std::puts(j.dump().c_str());
    return kExitOk;
  }
  std::printf(
      "1920x1080 GRAY8, 9x6 board of 5 mm at ~0.3 m (%zu frames of a closed loop) and a "
      "frame without a board; one thread\n\n",
      board.size());
  std::printf("%-26s %-6s %7s %9s %9s %9s %9s %10s %7s %9s\n", "method", "frames", "runs",
              "mean ms", "p50 ms", "p99 ms", "max ms", "allocs/fr", "found", "x proto");
  for (const Figures& f : rows) {
    std::printf("%-26s %-6s %7ld %9.3f %9.3f %9.3f %9.3f %10.1f %6.0f%% %9.4f\n", f.method.c_str(),
                f.frames.c_str(), f.runs, f.meanMs, f.p50Ms, f.p99Ms, f.maxMs,
                f.allocationsPerFrame, 100 * f.foundRate, f.ratioToPrototype);
  }
  std::printf("\npeak RSS %.1f MB\n", peakRssMb);
  return kExitOk;
}

}  // namespace

CommandRunner addBenchCommand(CLI::App& app) {
  auto options = std::make_shared<BenchOptions>();
  CLI::App* sub = app.add_subcommand(
      "bench",
      "time the prototype's method, findChessboardCornersSB, our full search and our "
      "tracking mode on the same 1080p frames");
  sub->add_option("--seconds", options->seconds, "time per method and frame kind, at least")
      ->capture_default_str();
  sub->add_option("--frames", options->frames, "frames in the moving-board loop")
      ->capture_default_str()
      ->check(CLI::Range(4, 1000));
  sub->add_option("--noisy-frames", options->noisyFrames,
                  "noisy frames of a far board for the bounded search (0: skip)")
      ->capture_default_str();
  sub->add_flag("--json", options->json, "one JSON object");
  return [options] { return runBench(*options); };
}

}  // namespace edgetrack
