// SPDX-License-Identifier: Apache-2.0
// Per-frame cost of the checkerboard tracker against the prototype's method, on the same frames.
#include <limits>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include "apps/common/bench_frames.h"
#include "common/heap.h"
#include "tracker/checkerboard_tracker.h"
#include "tracker/grid_refiner.h"

namespace edgetrack {
namespace {

// The frames of `edgetrack bench` (apps/common/bench_frames.h): 24 of the prototype's board on a
// closed loop around 0.3 m, and one without a board.
struct Frames {
  CameraModel camera = CameraModel::fromVerticalFov(1920, 1080, 60);
  std::vector<MemorySource::Image> images;
  std::vector<MemorySource::Image> emptyImage;
  std::vector<cv::Mat> board;
  cv::Mat empty;

  Frames() {
    std::string error;
    images = renderBoardLoop(24, &error);
    emptyImage = renderEmptyFrame(&error);
    if (images.empty() || emptyImage.empty()) throw std::runtime_error(error);
    for (auto& im : images) board.emplace_back(im.height, im.width, CV_8UC1, im.pixels.data());
    empty =
        cv::Mat(emptyImage[0].height, emptyImage[0].width, CV_8UC1, emptyImage[0].pixels.data());
  }
};

const Frames& frames() {
  static const Frames f;
  return f;
}

void BM_PrototypeBoard(benchmark::State& state) {
  const Frames& f = frames();
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(prototypeSolve(f.board[i++ % f.board.size()], f.camera));
}

void BM_PrototypeNoBoard(benchmark::State& state) {
  const Frames& f = frames();
  for (auto _ : state) benchmark::DoNotOptimize(prototypeSolve(f.empty, f.camera));
}

void trackerRun(benchmark::State& state, bool withBoard, bool gridRefinement, bool tracking,
                bool fastCheck = true, double centredBelowPx = 12.0) {
  const Frames& f = frames();
  CheckerboardOptions options;
  options.fastCheck = fastCheck;
  options.centredProfilesBelowPx = centredBelowPx;
  options.gridRefinement = gridRefinement;
  options.trackingMode = tracking;
  std::string error;
  auto dut = CheckerboardTracker::create(1, BoardSpec{9, 6, 0.005}, options, &error);
  TargetObservation obs;
  std::size_t i = 0;
  int found = 0;
  for (auto _ : state) {
    dut->process(withBoard ? f.board[i++ % f.board.size()] : f.empty, f.camera, obs);
    found += obs.found;
  }
  state.counters["found"] = benchmark::Counter(found, benchmark::Counter::kAvgIterations);
}

// The grid refiner alone, on the corners the tracker found on each frame, with the frames halved
// (area-averaged): squares of ~7.8 px, a board at ~0.6 m, where the refiner reads centred
// profiles (under 12 px); against the fixed-band centroids they replaced there.
// Full size (`halve` false): squares of ~15.6 px, a board at ~0.3 m, where the refiner reads
// centroids by default (centredBelowPx 12); `centred` gives them profiles too.
void gridRefinerRun(benchmark::State& state, bool centred, bool halve = true) {
  const Frames& f = frames();
  std::string error;
  auto finder = CheckerboardTracker::create(1, BoardSpec{9, 6, 0.005}, {}, &error);
  CameraModel half = f.camera;
  if (halve) {
    half.width /= 2;
    half.height /= 2;
    half.fx *= 0.5;
    half.fy *= 0.5;
    half.cx = (half.cx + 0.5) * 0.5 - 0.5;
    half.cy = (half.cy + 0.5) * 0.5 - 0.5;
  }
  std::vector<cv::Mat> images;
  std::vector<std::vector<cv::Point2f>> start;
  TargetObservation obs;
  for (const cv::Mat& frame : f.board) {
    finder->reset();
    finder->process(frame, f.camera, obs);
    if (!obs.found) continue;
    start.push_back(finder->corners());
    if (!halve) {
      images.push_back(frame);
      continue;
    }
    cv::Mat small;
    cv::resize(frame, small, cv::Size(half.width, half.height), 0, 0, cv::INTER_AREA);
    images.push_back(small);
    for (cv::Point2f& c : start.back())
      c = (c + cv::Point2f(0.5f, 0.5f)) * 0.5f - cv::Point2f(0.5f, 0.5f);
  }
  if (start.empty()) {
    state.SkipWithError("no board found");
    return;
  }
  GridRefinerOptions options;
  options.centredProfiles = centred;
  if (centred) options.centredBelowPx = std::numeric_limits<double>::infinity();
  GridRefiner dut(9, 6, options);
  std::vector<cv::Point2f> corners;
  std::size_t i = 0;
  int refined = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % start.size();
    corners = start[k];
    refined += dut.refine(images[k], half, corners) ? 1 : 0;
  }
  state.counters["refined"] = benchmark::Counter(refined, benchmark::Counter::kAvgIterations);
}
void BM_GridRefinerCentredProfiles(benchmark::State& state) { gridRefinerRun(state, true); }
void BM_GridRefinerFixedBand(benchmark::State& state) { gridRefinerRun(state, false); }
void BM_GridRefinerFullSizeCentroids(benchmark::State& state) {
  gridRefinerRun(state, false, false);
}
void BM_GridRefinerFullSizeCentredProfiles(benchmark::State& state) {
  gridRefinerRun(state, true, false);
}

void BM_TrackerBoard(benchmark::State& state) { trackerRun(state, true, true, false); }
void BM_TrackerBoardNoGridRefinement(benchmark::State& state) {
  trackerRun(state, true, false, false);
}
void BM_TrackerBoardTracking(benchmark::State& state) { trackerRun(state, true, true, true); }
// Tracking with centred profiles on every board (CheckerboardOptions::centredProfilesBelowPx).
void BM_TrackerBoardTrackingProfiles(benchmark::State& state) {
  trackerRun(state, true, true, true, true, 1e4);
}
void BM_TrackerNoBoard(benchmark::State& state) { trackerRun(state, false, true, false); }
// Without the fast check: the full search through the X-junction locator's regions first.
void BM_TrackerBoardNoFastCheck(benchmark::State& state) {
  trackerRun(state, true, true, false, false);
}
void BM_TrackerNoBoardNoFastCheck(benchmark::State& state) {
  trackerRun(state, false, true, false, false);
}

BENCHMARK(BM_PrototypeBoard)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_TrackerBoard)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_TrackerBoardNoGridRefinement)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_TrackerBoardTracking)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_TrackerBoardTrackingProfiles)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_GridRefinerFixedBand)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_GridRefinerCentredProfiles)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_GridRefinerFullSizeCentroids)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_GridRefinerFullSizeCentredProfiles)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_TrackerBoardNoFastCheck)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PrototypeNoBoard)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_TrackerNoBoard)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_TrackerNoBoardNoFastCheck)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace edgetrack

int main(int argc, char** argv) {
  edgetrack::configureHeapForFrames();  // the daemon's heap settings, so the figures are its
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
