// SPDX-License-Identifier: Apache-2.0
// Per-frame cost of AprilTag targets: libapriltag's detect alone, our full detection, tracking.
#include <apriltag/apriltag.h>

#include <benchmark/benchmark.h>

#include "tag_image.h"
#include "tracker/apriltag.h"
#include "tracker/apriltag_family.h"

namespace edgetrack {
namespace {

constexpr int kFrames = 16;

// 1080p frames of a 50 mm tag36h11 at ~0.6 m and a 50 mm tagged cube at ~0.5 m, moving
// smoothly, with sensor noise (sigma 1); played forwards then backwards so tracking loops.
struct Frames {
  CameraModel camera = CameraModel::fromVerticalFov(1920, 1080, 60);
  TagLayout cube = cubeLayout("cube", TagFamily::kTag36h11, 0.05, 0.04, 10);
  std::vector<cv::Mat> images;

  Frames() {
    test::TagImageOptions o;
    o.noiseSigma = 1;
    for (int f = 0; f < kFrames; ++f) {
      const double s = f / double(kFrames);
      test::SceneTag tag;
      tag.id = 3;
      tag.sizeM = 0.05;
      tag.paperM = 0.07;
      tag.tagToCamera = test::tagPoseFacing(0.6, {0.2 * s, 0.3 - 0.2 * s, 0.1});
      tag.tagToCamera.positionM.x() = -0.12 + 0.01 * s;
      Pose cubePose;
      cubePose.positionM = Eigen::Vector3d(0.1, 0.02 * s, 0.5);
      cubePose.orientation =
          Eigen::AngleAxisd(0.5 + 0.3 * s, Eigen::Vector3d(0.2, 1, 0.3).normalized()) *
          Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX());
      std::vector<test::SceneTag> scene = test::layoutScene(cube, cubePose);
      scene.push_back(tag);
      o.seed = static_cast<uint64_t>(f + 1);
      images.push_back(test::renderTags(scene, camera, o));
    }
  }
  const cv::Mat& at(std::size_t i) const {
    const std::size_t period = 2 * kFrames - 2;
    const std::size_t p = i % period;
    return images[p < kFrames ? p : period - p];
  }
};

const Frames& frames() {
  static const Frames f;
  return f;
}

// libapriltag alone, as its own example uses it (decimate 2, one thread), results freed.
void BM_LibapriltagDetect(benchmark::State& state) {
  const Frames& f = frames();
  auto family = TagFamilyHandle::create(TagFamily::kTag36h11);
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family_bits(td, family->get(), 1);
  td->quad_decimate = 2;
  td->nthreads = 1;
  std::size_t i = 0;
  int detections = 0;
  for (auto _ : state) {
    const cv::Mat& g = f.at(i++);
    image_u8_t im{g.cols, g.rows, static_cast<int32_t>(g.step[0]), g.data};
    zarray_t* d = apriltag_detector_detect(td, &im);
    detections += zarray_size(d);
    apriltag_detections_destroy(d);
  }
  apriltag_detector_destroy(td);
  state.counters["tags_per_frame"] = benchmark::Counter(detections / double(state.iterations()));
}

// Ours on the same frames: a tag target and the cube sharing one detector, as the daemon runs
// them; `tracking` off = full detection every frame (libapriltag, edge polish, IPPE, LM).
// `withCube` false: the tag target alone (the cube is still in the frames).
void runTargets(benchmark::State& state, bool tracking, bool withCube = true) {
  const Frames& f = frames();
  AprilTagOptions o;
  o.trackingMode = tracking;
  std::string error;
  auto detector = AprilTagDetector::create(o, &error);
  auto tag = makeAprilTagTracker(1, detector, 3, 0.05, &error);
  auto cube = makeTagBundleTracker(2, detector, f.cube, &error);
  if (!tag || !cube) {
    state.SkipWithError(error.c_str());
    return;
  }
  TargetObservation a, b;
  std::size_t i = 0;
  uint64_t seq = 0;
  int found = 0, trackedFrames = 0;
  for (auto _ : state) {
    const cv::Mat& g = f.at(i++);
    ++seq;
    tag->beginFrame(seq);
    cube->beginFrame(seq);
    tag->process(g, f.camera, a);
    if (withCube) {
      cube->process(g, f.camera, b);
    } else {
      b = a;  // counted as the tag again below
    }
    found += a.found + (withCube ? b.found : 0);
    trackedFrames += (a.flags & b.flags & obsflags::kTracked) != 0;
  }
  state.counters["found_per_frame"] = benchmark::Counter(found / double(state.iterations()));
  state.counters["both_tracked"] = benchmark::Counter(trackedFrames / double(state.iterations()));
}

void BM_OursFullDetection(benchmark::State& state) { runTargets(state, false); }
void BM_OursTracking(benchmark::State& state) { runTargets(state, true); }
void BM_OursTrackingTagAlone(benchmark::State& state) { runTargets(state, true, false); }

BENCHMARK(BM_LibapriltagDetect)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OursFullDetection)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OursTracking)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OursTrackingTagAlone)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace edgetrack

BENCHMARK_MAIN();
