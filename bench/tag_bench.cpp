// SPDX-License-Identifier: Apache-2.0
// Per-frame cost of AprilTag targets: libapriltag's detect alone, our full detection, tracking.
#include <apriltag/apriltag.h>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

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

// Scenes for the detector settings: the tag and cube frames above, and three without a tag,
// each 1080p with sensor noise: a blank wall (flat grey, sigma 2), strong noise (sigma 16) and
// clutter (random grey boxes and lines, sigma 2).
enum Scene { kTags, kBlank, kNoise, kClutter };

const cv::Mat& sceneFrame(int scene) {
  static const std::vector<cv::Mat> images = [] {
    std::vector<cv::Mat> out;
    out.push_back(frames().images[kFrames / 2]);
    cv::RNG rng(7);
    for (const double sigma : {2.0, 16.0, 2.0}) {
      cv::Mat m(1080, 1920, CV_8UC1, cv::Scalar(120));
      if (out.size() == 3) {
        for (int k = 0; k < 400; ++k) {
          const cv::Point a(rng.uniform(0, 1920), rng.uniform(0, 1080));
          const cv::Point b(a.x + rng.uniform(-200, 200), a.y + rng.uniform(-200, 200));
          const cv::Scalar grey(rng.uniform(20, 235));
          if (k % 2 == 0) {
            cv::rectangle(m, a, b, grey, cv::FILLED);
          } else {
            cv::line(m, a, b, grey, rng.uniform(1, 6));
          }
        }
      }
      cv::Mat noise(m.size(), CV_32F);
      rng.fill(noise, cv::RNG::NORMAL, 0, sigma);
      cv::Mat f;
      m.convertTo(f, CV_32F);
      f += noise;
      f.convertTo(m, CV_8UC1);
      out.push_back(m);
    }
    return out;
  }();
  return images[static_cast<std::size_t>(scene)];
}

// libapriltag as the daemon configures it ([apriltag]: decimate, min_white_black_diff, blur
// sigma x 10), one scene per run: CPU time per detection, and tags kept (decision margin >= 30).
void BM_DetectSettings(benchmark::State& state) {
  const cv::Mat& g = sceneFrame(static_cast<int>(state.range(0)));
  auto family = TagFamilyHandle::create(TagFamily::kTag36h11);
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family_bits(td, family->get(), 1);
  td->quad_decimate = static_cast<float>(state.range(1));
  td->qtp.min_white_black_diff = static_cast<int>(state.range(2));
  td->quad_sigma = static_cast<float>(state.range(3) / 10.0);
  td->nthreads = 1;
  int kept = 0;
  for (auto _ : state) {
    image_u8_t im{g.cols, g.rows, static_cast<int32_t>(g.step[0]), g.data};
    zarray_t* d = apriltag_detector_detect(td, &im);
    for (int k = 0; k < zarray_size(d); ++k) {
      apriltag_detection_t* det = nullptr;
      zarray_get(d, k, &det);
      kept += det->decision_margin >= 30 ? 1 : 0;
    }
    apriltag_detections_destroy(d);
  }
  apriltag_detector_destroy(td);
  state.counters["tags_kept"] = benchmark::Counter(kept / double(state.iterations()));
}

BENCHMARK(BM_LibapriltagDetect)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OursFullDetection)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OursTracking)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OursTrackingTagAlone)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DetectSettings)
    ->ArgNames({"scene", "decimate", "min_wb_diff", "blur_x10"})
    ->ArgsProduct({{kTags, kBlank, kNoise, kClutter}, {2, 3}, {5, 15, 30}, {0, 8}})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace edgetrack

BENCHMARK_MAIN();
