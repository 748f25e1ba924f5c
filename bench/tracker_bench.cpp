// SPDX-License-Identifier: Apache-2.0
// Per-frame cost of the checkerboard tracker against the prototype's method, on the same frames.
#include <malloc.h>

#include <cmath>
#include <numbers>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "sim_source/renderer.h"
#include "tracker/checkerboard_tracker.h"

namespace edgetrack {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Eight 1920x1080 frames of the prototype's board (9x6 inner corners, 5 mm) at 0.25-0.35 m,
// tilted up to 25 degrees, and one frame with no board (the sky background only).
struct Frames {
  CameraModel camera = CameraModel::fromVerticalFov(1920, 1080, 60);
  std::vector<cv::Mat> board;
  cv::Mat empty;

  Frames() {
    std::string error;
    auto renderer = Renderer::create(camera, &error);
    if (!renderer) throw std::runtime_error(error);
    Scene scene;
    scene.background = Background::sky();
    for (int k = 0; k < 8; ++k) {
      scene.count = 1;
      SceneTarget& t = scene.targets[0];
      t.pose.orientation = orientationFromRollPitchYaw(
          {20 * std::sin(k) * kDeg, 25 * std::cos(1.3 * k) * kDeg, 25 * std::sin(0.7 * k) * kDeg});
      t.pose.positionM =
          Eigen::Vector3d(0.02 * std::sin(k), 0.01 * std::cos(k), 0.3 + 0.05 * std::sin(2.0 * k)) -
          t.pose.orientation * checkerboardCentreM(t.board);
      cv::Mat image(camera.height, camera.width, CV_8UC1);
      renderer->render(scene, PixelFormat::kGray8, image.data, camera.width);
      board.push_back(image);
    }
    scene.count = 0;
    empty.create(camera.height, camera.width, CV_8UC1);
    renderer->render(scene, PixelFormat::kGray8, empty.data, camera.width);
  }
};

const Frames& frames() {
  static const Frames f;
  return f;
}

// The research prototype's solver, as its Flask server ran it per submitted picture.
bool prototypeMethod(const cv::Mat& gray, const CameraModel& c, cv::Vec3d& rvec, cv::Vec3d& tvec) {
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCorners(gray, cv::Size(9, 6), corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return false;
  }
  cv::cornerSubPix(gray, corners, cv::Size(11, 11), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::MAX_ITER, 30, 0.001));
  std::vector<cv::Point3f> object;
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 9; ++i) object.emplace_back(i * 0.005f, j * 0.005f, 0.0f);
  }
  const cv::Matx33d k(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  return cv::solvePnP(object, corners, k, cv::noArray(), rvec, tvec);
}

void BM_PrototypeBoard(benchmark::State& state) {
  const Frames& f = frames();
  std::size_t i = 0;
  cv::Vec3d r, t;
  for (auto _ : state) {
    benchmark::DoNotOptimize(prototypeMethod(f.board[i++ % f.board.size()], f.camera, r, t));
  }
}

void BM_PrototypeNoBoard(benchmark::State& state) {
  const Frames& f = frames();
  cv::Vec3d r, t;
  for (auto _ : state) benchmark::DoNotOptimize(prototypeMethod(f.empty, f.camera, r, t));
}

void trackerRun(benchmark::State& state, bool withBoard, bool gridRefinement) {
  const Frames& f = frames();
  CheckerboardOptions options;
  options.gridRefinement = gridRefinement;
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

void BM_TrackerBoard(benchmark::State& state) { trackerRun(state, true, true); }
void BM_TrackerBoardNoGridRefinement(benchmark::State& state) { trackerRun(state, true, false); }
void BM_TrackerNoBoard(benchmark::State& state) { trackerRun(state, false, true); }

BENCHMARK(BM_PrototypeBoard)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_TrackerBoard)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_TrackerBoardNoGridRefinement)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PrototypeNoBoard)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_TrackerNoBoard)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace edgetrack

int main(int argc, char** argv) {
  // The daemon's heap settings (apps/common/heap.h), so the figures are the daemon's.
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
