// SPDX-License-Identifier: Apache-2.0
// Tracking mode for tags and tag bundles allocates nothing: 1,000 frames through the Tracker.
//
// malloc and operator new are interposed in this binary (common/alloc_counter.h) and count
// calls made on the calling thread only: the detector's worker thread (libapriltag allocates on
// every detection) is not counted, the frame path is.
#include <malloc.h>

#include <cstdlib>
#include <functional>

#include <gtest/gtest.h>

#include "common/alloc_counter.h"
#include "tag_image.h"
#include "tracker/apriltag.h"
#include "tracker/apriltag_internal.h"
#include "tracker/tracker.h"

namespace edgetrack {
namespace {

constexpr int kPathFrames = 16;

class AprilTagAllocationTest : public ::testing::Test {
 protected:
  void SetUp() override {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "the sanitizer's allocator replaces malloc; this test needs its own";
#endif
    // The daemon's heap settings (common/heap.h).
    mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
    // A tag and a cube moving smoothly; played forwards then backwards, so the path loops.
    for (int f = 0; f < kPathFrames; ++f) {
      const double s = f / double(kPathFrames);
      test::SceneTag tag;
      tag.id = 3;
      tag.sizeM = 0.05;
      tag.paperM = 0.07;
      tag.tagToCamera = test::tagPoseFacing(0.6, {0.2 * s, 0.3 - 0.2 * s, 0.1});
      tag.tagToCamera.positionM.x() = -0.12 + 0.01 * s;
      Pose cubePose;
      cubePose.positionM = Eigen::Vector3d(0.1, 0.02 * s, 0.55);
      cubePose.orientation =
          Eigen::AngleAxisd(0.5 + 0.3 * s, Eigen::Vector3d(0.2, 1, 0.3).normalized()) *
          Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX());
      std::vector<test::SceneTag> scene = test::layoutScene(cube_, cubePose);
      scene.push_back(tag);
      frames_.push_back(test::renderTags(scene, camera_));
    }
    make({});
  }
  void make(const AprilTagOptions& options) {
    std::string error;
    detector_ = AprilTagDetector::create(options, &error);
    ASSERT_NE(detector_, nullptr) << error;
    std::vector<std::unique_ptr<TargetTracker>> targets;
    targets.push_back(makeAprilTagTracker(1, detector_, 3, 0.05, &error));
    ASSERT_NE(targets.back(), nullptr) << error;
    targets.push_back(makeTagBundleTracker(2, detector_, cube_, &error));
    ASSERT_NE(targets.back(), nullptr) << error;
    dut_ = Tracker::create(camera_, std::move(targets), &error);
    ASSERT_NE(dut_, nullptr) << error;
  }
  const cv::Mat& frame(int i) const {
    const int period = 2 * kPathFrames - 2;
    const int p = i % period;
    return frames_[static_cast<std::size_t>(p < kPathFrames ? p : period - p)];
  }
  int step(int i, TrackResult& result) {
    const cv::Mat& image = frame(i);
    FrameView view;
    view.data = image.data;
    view.width = image.cols;
    view.height = image.rows;
    view.strideBytes = static_cast<int>(image.step[0]);
    view.sizeBytes = image.total();
    view.format = PixelFormat::kGray8;
    return dut_->process(view, result);
  }

  const CameraModel camera_ = CameraModel::fromVerticalFov(1920, 1080, 60);
  const TagLayout cube_ = cubeLayout("cube", TagFamily::kTag36h11, 0.05, 0.04, 10);
  std::vector<cv::Mat> frames_;
  std::shared_ptr<AprilTagDetector> detector_;
  std::unique_ptr<Tracker> dut_;
};

TEST_F(AprilTagAllocationTest, CountsAnAllocationWhenThereIsOne) {
  // The counter itself must work, or a zero below would prove nothing.
  AllocationCounter::start();
  void* volatile p = std::malloc(16);
  const long counted = AllocationCounter::stop();
  std::free(p);
  EXPECT_EQ(counted, 1);
}

void expectThousandTrackedFramesAllocateNothing(TrackResult& result,
                                                const std::function<int(int)>& step,
                                                const std::function<void()>& settle = {}) {
  for (int i = 0; i < 2 * kPathFrames; ++i) {
    ASSERT_EQ(step(i), 0);
    if (settle) settle();  // acquisition: each detection collected by the next frame
  }
  int tracked[2] = {0, 0};
  AllocationCounter::start();
  for (int i = 0; i < 1000; ++i) {
    step(i);
    for (int k = 0; k < 2; ++k) {
      tracked[k] += result.targets[static_cast<std::size_t>(k)].found &&
                    (result.targets[static_cast<std::size_t>(k)].flags & obsflags::kTracked) != 0;
    }
  }
  const long allocations = AllocationCounter::stop();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(tracked[0], 1000) << "the tag must be tracked in every frame";
  EXPECT_EQ(tracked[1], 1000) << "the cube must be tracked in every frame";
  EXPECT_GE(result.targets[1].tagCount, 2);
}

TEST_F(AprilTagAllocationTest, ThousandTrackedFramesAllocateNothing) {
  TrackResult result;
  expectThousandTrackedFramesAllocateNothing(result, [&](int i) { return step(i, result); });
}

// The daemon's mode: the cube's periodic detections start (a copy into the worker's buffer) and
// are collected on the frame thread; neither allocates after the first.
TEST_F(AprilTagAllocationTest, ThousandTrackedFramesWithBackgroundDetectionAllocateNothing) {
  AprilTagOptions o;
  o.background = true;
  o.maxCpuShare = 0.25;
  make(o);
  TrackResult result;
  auto& search = *detector_->impl().search;
  // Waiting for the worker now and then (it allocates nothing) makes sure detections are
  // collected inside the counted frames, however slowly the worker runs.
  expectThousandTrackedFramesAllocateNothing(
      result,
      [&](int i) {
        if (i % 15 == 7) search.wait();
        return step(i, result);
      },
      [&] { search.wait(); });
  EXPECT_GE(detector_->counters().fullDetections, 5u);
}

}  // namespace
}  // namespace edgetrack
