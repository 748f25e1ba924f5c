// SPDX-License-Identifier: Apache-2.0
// edgetrack bench: per-frame cost of each checkerboard method on the same 1080p frames, one run.
#include <sys/resource.h>
#include <time.h>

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

#include "apps/common/bench_frames.h"
#include "apps/common/exit_codes.h"
#include "apps/edgetrack/commands.h"
#include "apps/edgetrack/progress.h"
#include "capture/memory_source.h"
#include "common/alloc_counter.h"
#include "common/clock.h"
#include "pipeline/pipeline.h"
#include "tracker/checkerboard_tracker.h"
#include "transport/lcm_bus.h"

namespace edgetrack {
namespace {

struct BenchOptions {
  double seconds = 2.0;  // per method and frame kind, at least
  int frames = 24;       // frames in the moving-board loop
  bool json = false;
  int noisyFrames = 8;      // noisy far frames for the bounded search; 0 skips them
  double pacedSeconds = 0;  // per method, for the CPU at a camera rate; 0 skips it
  double pacedHz = 40;
  std::string pacedUrl;   // LCM URL the paced daemon path publishes to; empty: a null bus
  bool progress = false;  // progress lines on stderr even when it is not a terminal
};

// Accepts every message and keeps nothing: the publisher's encode path without a network.
class NullBus final : public MessageBus {
 public:
  int publish(const char*, const uint8_t*, std::size_t) override { return 0; }
};

struct Paced {
  std::string method;
  long frames = 0;
  long found = 0;
  double wallS = 0;
  double cpuS = 0;  // user + system of the whole process over the span
  double cpuPercent() const { return wallS > 0 ? 100 * cpuS / wallS : 0; }
};

double threadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

double processCpuS() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Calls `frame` at `hz` on absolute deadlines (as a camera delivers frames) for `seconds`, and
// measures the CPU the process spent meanwhile, sleeping included (its wake-ups are a cost too).
Paced runPaced(const std::string& name, double hz, double seconds,
               const std::function<bool()>& frame) {
  Paced out;
  out.method = name;
  const auto periodNs = static_cast<int64_t>(1e9 / hz);
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  const double cpu0 = processCpuS();
  const auto begin = std::chrono::steady_clock::now();
  const long total = std::lround(seconds * hz);
  for (long n = 0; n < total; ++n) {
    out.found += frame();
    ++out.frames;
    next.tv_nsec += periodNs;
    while (next.tv_nsec >= 1000000000) {
      next.tv_nsec -= 1000000000;
      ++next.tv_sec;
    }
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr) == EINTR) {
    }
  }
  out.wallS = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  out.cpuS = processCpuS() - cpu0;
  return out;
}

struct Figures {
  std::string method;
  std::string frames;  // "board" or "empty"
  long runs = 0;
  double meanMs = 0, p50Ms = 0, p99Ms = 0, maxMs = 0;
  // CPU time of the calling thread per frame: on a shared machine, wall time also counts the
  // time the thread waited for a core; this does not.
  double cpuMeanMs = 0;
  double cpuRatioToPrototype = 0;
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
  double cpuSum = 0;
  long allocations = 0;
  long found = 0;
  const auto begin = std::chrono::steady_clock::now();
  std::size_t i = 0;
  while (ms.size() < frames.size() ||
         std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count() <
             seconds) {
    const cv::Mat& f = frames[i++ % frames.size()];
    AllocationCounter::start();
    const double c0 = threadCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = method(f);
    const auto t1 = std::chrono::steady_clock::now();
    cpuSum += threadCpuMs() - c0;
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
  out.cpuMeanMs = cpuSum / ms.size();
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
  const long steps = 7 + (o.pacedSeconds > 0 ? 2 : 0) + (o.noisyFrames > 0 ? 1 : 0);
  ProgressLine line("bench", "measurements", steps, o.progress);
  long stepsDone = 0;
  const auto add = [&](Figures f) {
    rows.push_back(std::move(f));
    line.update(++stepsDone, (rows.back().method + ", " + rows.back().frames).c_str());
  };
  add(measure("prototype", "board", board, prototype, o.seconds));
  add(measure("findChessboardCornersSB", "board", board, sectorBased, o.seconds));
  add(measure("ours, full search", "board", board, ours(false), o.seconds));
  add(measure("ours, tracking", "board", board, ours(true), o.seconds));
  add(measure("prototype", "empty", none, prototype, o.seconds));
  add(measure("findChessboardCornersSB", "empty", none, sectorBased, o.seconds));
  add(measure("ours, full search", "empty", none, ours(false), o.seconds));
  // CPU at a camera's rate (before the noisy frames: OpenCV's searches on those cannot be
  // stopped and keep a worker busy long after): the daemon's whole frame path (dequeue, track,
  // encode, publish, requeue; Pipeline::step as edgetrackd runs it) and the prototype's method,
  // each paced at pacedHz on the same board frames.
  std::vector<Paced> paced;
  if (o.pacedSeconds > 0) {
    MemorySource::Config sc;
    sc.images = loop;
    sc.loop = true;
    sc.nominalFps = o.pacedHz;
    auto source = MemorySource::create(std::move(sc), &error);
    std::vector<std::unique_ptr<TargetTracker>> targets;
    targets.push_back(CheckerboardTracker::create(1, BoardSpec{9, 6, 0.005}, {}, &error));
    auto tracker =
        targets.back() && source ? Tracker::create(camera, std::move(targets), &error) : nullptr;
    std::unique_ptr<MessageBus> bus;
    if (o.pacedUrl.empty()) {
      bus = std::make_unique<NullBus>();
    } else {
      bus = LcmBus::create(o.pacedUrl, &error);
    }
    if (!tracker || !bus || source->start() != 0) {
      std::fprintf(stderr, "edgetrack bench: cannot set up the paced frame path: %s\n",
                   error.c_str());
      return kExitRuntime;
    }
    Publisher publisher(*bus, PublisherChannels{}, 0);
    Pipeline pipeline(*source, *tracker, publisher, PipelineOptions{});
    const auto step = [&] {
      pipeline.step(0);
      pipeline.publishStatusIfDue(monotonicUtime());
      return pipeline.lastResult().count > 0 && pipeline.lastResult().targets[0].found;
    };
    for (std::size_t n = 0; n < 2 * loop.size(); ++n) step();  // warm-up: tracking locked on
    paced.push_back(runPaced(o.pacedUrl.empty() ? "daemon frame path, tracking, null bus"
                                                : "daemon frame path, tracking, LCM",
                             o.pacedHz, o.pacedSeconds, step));
    line.update(++stepsDone, paced.back().method.c_str());
    source->stop();
    std::size_t next = 0;
    paced.push_back(runPaced("prototype", o.pacedHz, o.pacedSeconds,
                             [&] { return prototypeSolve(board[next++ % board.size()], camera); }));
    line.update(++stepsDone, "prototype, paced");
  }

  // The frames that stall OpenCV's search for minutes: the board at 0.95 m with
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
    add(measure("ours, bounded 40 ms", "noisy", noisy, ours(true, 40), o.seconds));
  }
  for (Figures& f : rows) {
    if (f.frames == "noisy") continue;  // the prototype cannot be timed there
    const Figures& base = f.frames == "board" ? rows[0] : rows[4];
    f.ratioToPrototype = f.meanMs / base.meanMs;
    f.cpuRatioToPrototype = f.cpuMeanMs / base.cpuMeanMs;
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
                              {"cpu_mean_ms", f.cpuMeanMs},
                              {"cpu_ratio_to_prototype", f.cpuRatioToPrototype},
                              {"p50_ms", f.p50Ms},
                              {"p99_ms", f.p99Ms},
                              {"max_ms", f.maxMs},
                              {"allocations_per_frame", f.allocationsPerFrame},
                              {"found_rate", f.foundRate},
                              {"ratio_to_prototype", f.ratioToPrototype}});
    }
    for (const Paced& p : paced) {
      j["paced"].push_back({{"method", p.method},
                            {"hz", o.pacedHz},
                            {"frames", p.frames},
                            {"found", p.found},
                            {"wall_s", p.wallS},
                            {"cpu_s", p.cpuS},
                            {"cpu_percent_of_a_core", p.cpuPercent()}});
    }
    std::puts(j.dump().c_str());
    return kExitOk;
  }
  std::printf(
      "1920x1080 GRAY8, 9x6 board of 5 mm at ~0.3 m (%zu frames of a closed loop) and a "
      "frame without a board; one thread\n\n",
      board.size());
  std::printf("%-26s %-6s %7s %9s %9s %9s %9s %10s %7s %9s %9s %11s\n", "method", "frames", "runs",
              "mean ms", "p50 ms", "p99 ms", "max ms", "allocs/fr", "found", "x proto", "cpu ms",
              "cpu x proto");
  for (const Figures& f : rows) {
    std::printf("%-26s %-6s %7ld %9.3f %9.3f %9.3f %9.3f %10.1f %6.0f%% %9.4f %9.3f %11.4f\n",
                f.method.c_str(), f.frames.c_str(), f.runs, f.meanMs, f.p50Ms, f.p99Ms, f.maxMs,
                f.allocationsPerFrame, 100 * f.foundRate, f.ratioToPrototype, f.cpuMeanMs,
                f.cpuRatioToPrototype);
  }
  if (!paced.empty()) {
    std::printf("\nCPU paced at %.0f Hz (process user + system over the span)\n", o.pacedHz);
    std::printf("%-40s %7s %7s %8s %8s %12s\n", "method", "frames", "found", "wall s", "cpu s",
                "% of a core");
    for (const Paced& p : paced) {
      std::printf("%-40s %7ld %7ld %8.1f %8.3f %12.3f\n", p.method.c_str(), p.frames, p.found,
                  p.wallS, p.cpuS, p.cpuPercent());
    }
    std::printf("ratio to the prototype: %.4f\n", paced[0].cpuS / paced[1].cpuS);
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
  sub->add_option("--paced-seconds", options->pacedSeconds,
                  "also measure CPU with the daemon's frame path and the prototype each paced "
                  "at --paced-hz for this long (0: skip)")
      ->capture_default_str();
  sub->add_option("--paced-hz", options->pacedHz, "camera rate of the paced CPU measure")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));
  sub->add_option("--paced-url", options->pacedUrl,
                  "LCM URL the paced frame path publishes to (empty: a null bus; use udpm only "
                  "inside tools/netns-run.sh)");
  sub->add_flag("--json", options->json, "one JSON object");
  sub->add_flag("--progress", options->progress,
                "progress lines on stderr every second even when it is not a terminal");
  return [options] { return runBench(*options); };
}

}  // namespace edgetrack
