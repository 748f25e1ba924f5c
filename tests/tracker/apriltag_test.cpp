// SPDX-License-Identifier: Apache-2.0
// Tests of tracker/apriltag.h: the shared detector and single-tag targets, on exact tag images.
#include "tracker/apriltag.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "tag_image.h"
#include "tracker/apriltag_internal.h"
#include "tracker/apriltag_pose.h"
#include "tracker/tracker.h"

namespace edgetrack {
namespace {

using test::renderTags;
using test::SceneTag;
using test::tagPoseFacing;

constexpr double kDeg = std::numbers::pi / 180;

CameraModel hdCamera() { return CameraModel::fromVerticalFov(1920, 1080, 60); }

SceneTag tagAt(int id, const Pose& pose, double sizeM = 0.05,
               TagFamily family = TagFamily::kTag36h11) {
  SceneTag s;
  s.family = family;
  s.id = id;
  s.sizeM = sizeM;
  s.paperM = sizeM * 1.5;
  s.tagToCamera = pose;
  return s;
}

double positionErrorM(const Pose& a, const Pose& b) { return (a.positionM - b.positionM).norm(); }
double angleErrorDeg(const Pose& a, const Pose& b) {
  return rotationAngleBetween(a.orientation, b.orientation) / kDeg;
}

class AprilTagTest : public ::testing::Test {
 protected:
  void make(AprilTagOptions options = {}, int tagId = 7, double sizeM = 0.05) {
    std::string error;
    detector_ = AprilTagDetector::create(options, &error);
    ASSERT_NE(detector_, nullptr) << error;
    dut_ = makeAprilTagTracker(3, detector_, tagId, sizeM, &error);
    ASSERT_NE(dut_, nullptr) << error;
  }
  TargetObservation run(const cv::Mat& image) {
    TargetObservation o;
    dut_->process(image, camera_, o);
    return o;
  }

  CameraModel camera_ = hdCamera();
  std::shared_ptr<AprilTagDetector> detector_;
  std::unique_ptr<TargetTracker> dut_;
};

TEST(AprilTagOptionsTest, ValidateNamesTheBadField) {
  EXPECT_EQ(AprilTagOptions{}.validate(), "");
  AprilTagOptions o;
  o.decimate = 0.5;
  EXPECT_NE(o.validate().find("decimate"), std::string::npos);
  o = {};
  o.maxHamming = 3;
  EXPECT_NE(o.validate().find("maxHamming"), std::string::npos);
  o = {};
  o.detectBudgetMs = -1;
  EXPECT_NE(o.validate().find("detectBudgetMs"), std::string::npos);
  std::string error;
  EXPECT_EQ(AprilTagDetector::create(o, &error), nullptr);
  EXPECT_NE(error.find("detectBudgetMs"), std::string::npos);
}

TEST(AprilTagFactoryTest, RejectsIdsOutsideTheFamilyAndBadSizes) {
  std::string error;
  AprilTagOptions o;
  o.family = TagFamily::kTag16h5;
  auto detector = AprilTagDetector::create(o, &error);
  ASSERT_NE(detector, nullptr) << error;
  EXPECT_EQ(makeAprilTagTracker(1, detector, 30, 0.05, &error), nullptr);
  EXPECT_NE(error.find("30"), std::string::npos);
  EXPECT_EQ(makeAprilTagTracker(1, detector, 3, 0.0, &error), nullptr);
  EXPECT_EQ(makeAprilTagTracker(1, nullptr, 3, 0.05, &error), nullptr);
  EXPECT_NE(makeAprilTagTracker(1, detector, 29, 0.05, &error), nullptr) << error;
}

// The corner index convention: detection corner k lies where tagCorner(k) projects, for every
// family and for the tag turned through all four quarter turns (libapriltag decodes rotated
// codes and reorders its corners: the order must follow the tag, not the image).
TEST(AprilTagDetectorTest, CornerKIsTagCornerKInEveryFamilyAndRoll) {
  const CameraModel camera = hdCamera();
  for (TagFamily family : {TagFamily::kTag36h11, TagFamily::kTagStandard41h12, TagFamily::kTag25h9,
                           TagFamily::kTag16h5}) {
    AprilTagOptions o;
    o.family = family;
    std::string error;
    auto dut = AprilTagDetector::create(o, &error);
    ASSERT_NE(dut, nullptr) << error;
    for (double rollDeg : {0.0, 90.0, 180.0, 270.0, 33.0}) {
      const Pose pose = tagPoseFacing(0.4, {rollDeg * kDeg, 20 * kDeg, -15 * kDeg});
      // tagStandard41h12's pattern reaches two cells beyond its square: paper to match.
      SceneTag s = tagAt(4, pose, 0.05, family);
      s.paperM = 0.05 * 2.2;
      const cv::Mat image = renderTags({s}, camera);
      dut->impl().beginStandaloneFrame();
      const DetectionResult r = dut->impl().request(image, std::chrono::steady_clock::now(), true);
      ASSERT_NE(r.fresh, nullptr);
      const TagDetection* d = r.fresh->find(4);
      ASSERT_NE(d, nullptr) << tagFamilyName(family) << " roll " << rollDeg;
      std::array<Eigen::Vector3d, 4> pts;
      for (int k = 0; k < 4; ++k) pts[static_cast<std::size_t>(k)] = tagCorner(k, 0.05);
      std::array<Eigen::Vector2d, 4> truth;
      ASSERT_TRUE(projectTagCorners(camera, pose, pts, truth));
      for (int k = 0; k < 4; ++k) {
        EXPECT_LT(
            (d->corners[static_cast<std::size_t>(k)] - truth[static_cast<std::size_t>(k)]).norm(),
            0.25)
            << tagFamilyName(family) << " roll " << rollDeg << " corner " << k;
      }
    }
  }
}

TEST_F(AprilTagTest, PoseMatchesGroundTruthAcrossDistancesAndTilts) {
  AprilTagOptions o;
  o.trackingMode = false;
  make(o);
  for (double distance : {0.3, 0.6, 1.0}) {
    for (const RollPitchYaw& a : {RollPitchYaw{0, 0.5, 0}, RollPitchYaw{1.0, -0.6, 0.4},
                                  RollPitchYaw{std::numbers::pi, 0.3, -0.5}}) {
      dut_->reset();
      const Pose truth = tagPoseFacing(distance, a);
      const TargetObservation obs = run(renderTags({tagAt(7, truth)}, camera_));
      ASSERT_TRUE(obs.found) << distance << " m, roll " << a.rollRad;
      EXPECT_EQ(obs.kind, TargetKind::kAprilTag);
      EXPECT_EQ(obs.targetId, 3);
      EXPECT_EQ(obs.tagCount, 1);
      EXPECT_EQ(obs.tagIds[0], 7);
      EXPECT_EQ(obs.cornerCount, 4);
      EXPECT_LT(positionErrorM(obs.pose, truth), 0.0005 * distance) << distance;
      EXPECT_LT(angleErrorDeg(obs.pose, truth), 1.0) << distance;
      EXPECT_NEAR(obs.pose.orientation.toRotationMatrix().determinant(), 1.0, 1e-9);
      EXPECT_GT(obs.pose.positionM.z(), 0);
      EXPECT_LE(obs.reprojectionErrorPx, o.maxReprojectionErrorPx);
      EXPECT_GT(obs.ambiguity, 0);
      EXPECT_LE(obs.ambiguity, 1);
    }
  }
}

TEST_F(AprilTagTest, AbsentTagIsNotFoundAndHasNoPose) {
  make();
  const TargetObservation obs = run(renderTags({tagAt(8, tagPoseFacing(0.5, {}))}, camera_));
  EXPECT_FALSE(obs.found);
  EXPECT_EQ(obs.flags & obsflags::kFound, 0u);
  EXPECT_EQ(obs.tagCount, 0);
}

TEST_F(AprilTagTest, FrameOfTheWrongSizeIsACalibrationMismatch) {
  make();
  const cv::Mat small(480, 640, CV_8UC1, cv::Scalar(128));
  const TargetObservation obs = run(small);
  EXPECT_FALSE(obs.found);
  EXPECT_NE(obs.flags & obsflags::kCalibrationMismatch, 0u);
}

// Tracking mode refines the predicted edges: it must be used on a moving tag and be as accurate
// as full detection on the same frames.
TEST_F(AprilTagTest, TrackingModeFollowsAMovingTagAsAccuratelyAsFullDetection) {
  make();
  AprilTagOptions full;
  full.trackingMode = false;
  std::string error;
  auto fullDetector = AprilTagDetector::create(full, &error);
  auto reference = makeAprilTagTracker(4, fullDetector, 7, 0.05, &error);
  ASSERT_NE(reference, nullptr) << error;
  double trackPos2 = 0, fullPos2 = 0, trackAng2 = 0, fullAng2 = 0;
  int tracked = 0;
  constexpr int kFrames = 30;
  for (int f = 0; f < kFrames; ++f) {
    const double s = f / double(kFrames);
    Pose truth = tagPoseFacing(0.5 + 0.1 * s, {0.3 * s, 0.4 - 0.6 * s, -0.3 + 0.5 * s});
    truth.positionM += Eigen::Vector3d(0.05 * s, -0.03 * s, 0);
    const cv::Mat image = renderTags({tagAt(7, truth)}, camera_);
    const TargetObservation t = run(image);
    TargetObservation r;
    reference->process(image, camera_, r);
    ASSERT_TRUE(t.found) << f;
    ASSERT_TRUE(r.found) << f;
    EXPECT_EQ(r.flags & obsflags::kTracked, 0u);
    if (f > 0) {
      EXPECT_NE(t.flags & obsflags::kTracked, 0u) << f;
      tracked += (t.flags & obsflags::kTracked) != 0;
      trackPos2 += std::pow(positionErrorM(t.pose, truth), 2);
      fullPos2 += std::pow(positionErrorM(r.pose, truth), 2);
      trackAng2 += std::pow(angleErrorDeg(t.pose, truth), 2);
      fullAng2 += std::pow(angleErrorDeg(r.pose, truth), 2);
    }
    EXPECT_EQ(t.tagIds[0], 7);
  }
  const double n = kFrames - 1;
  const double trackPos = std::sqrt(trackPos2 / n), fullPos = std::sqrt(fullPos2 / n);
  const double trackAng = std::sqrt(trackAng2 / n), fullAng = std::sqrt(fullAng2 / n);
  RecordProperty("tracking_position_rms_mm", std::to_string(trackPos * 1000));
  RecordProperty("full_position_rms_mm", std::to_string(fullPos * 1000));
  std::printf(
      "tracking: position RMS %.4f mm, angle RMS %.4f deg; full detection: %.4f mm, "
      "%.4f deg (%d/%d frames tracked)\n",
      trackPos * 1000, trackAng, fullPos * 1000, fullAng, tracked, kFrames - 1);
  EXPECT_LT(trackPos, std::max(1.5 * fullPos, 0.0005));
  EXPECT_LT(trackAng, std::max(1.5 * fullAng, 0.2));
}

// Tracking verifies the code: a different tag where the tracked one was predicted is refused.
TEST_F(AprilTagTest, TrackingRefusesADifferentTagAtThePredictedPlace) {
  make();
  const Pose pose = tagPoseFacing(0.5, {0.2, 0.3, 0.1});
  ASSERT_TRUE(run(renderTags({tagAt(7, pose)}, camera_)).found);
  ASSERT_TRUE(run(renderTags({tagAt(7, pose)}, camera_)).flags & obsflags::kTracked);
  const TargetObservation other = run(renderTags({tagAt(9, pose)}, camera_));
  EXPECT_FALSE(other.found);
}

TEST_F(AprilTagTest, NoFlipBetweenIppeSolutionsAcrossARotationSweep) {
  for (bool tracking : {false, true}) {
    AprilTagOptions o;
    o.trackingMode = tracking;
    make(o);
    int ambiguous = 0;
    for (int step = -30; step <= 30; ++step) {
      const double yaw = step * 2 * kDeg;
      const Pose truth = tagPoseFacing(0.5, {0.1, 0.15, yaw});
      const TargetObservation obs = run(renderTags({tagAt(7, truth)}, camera_));
      ASSERT_TRUE(obs.found) << "tracking " << tracking << " yaw " << yaw / kDeg;
      EXPECT_LT(angleErrorDeg(obs.pose, truth), 1.0)
          << "tracking " << tracking << " yaw " << yaw / kDeg << " ambiguity " << obs.ambiguity;
      ambiguous += (obs.flags & obsflags::kAmbiguous) != 0;
    }
    std::printf("tracking %d: %d of 61 frames flagged ambiguous\n", tracking, ambiguous);
  }
}

// A small tag far away and face-on: the two planar solutions explain the corners almost equally
// well, and the ambiguity says so; a large, strongly tilted tag is unambiguous. With sensor noise
// (sigma 2 grey levels): on exact corners every error ratio tends to 0.
TEST_F(AprilTagTest, AmbiguityIsNearOneForAFarFaceOnTagAndLowForANearTiltedOne) {
  AprilTagOptions o;
  o.trackingMode = false;
  make(o);
  test::TagImageOptions noisy;
  noisy.noiseSigma = 2;
  double farSum = 0;
  double nearMax = 0;
  constexpr int kSeeds = 5;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    noisy.seed = static_cast<uint64_t>(seed);
    dut_->reset();
    const TargetObservation far =
        run(renderTags({tagAt(7, tagPoseFacing(1.8, {0.2, 0, 0}))}, camera_, noisy));
    ASSERT_TRUE(far.found) << seed;
    dut_->reset();
    const TargetObservation near =
        run(renderTags({tagAt(7, tagPoseFacing(0.3, {0, 0.9, 0.2}))}, camera_, noisy));
    ASSERT_TRUE(near.found) << seed;
    std::printf("ambiguity (seed %d): far face-on %.3f, near tilted %.3f\n", seed, far.ambiguity,
                near.ambiguity);
    farSum += far.ambiguity;
    nearMax = std::max(nearMax, near.ambiguity);
  }
  // Measured here: 0.47-0.92 far (mean 0.78), at most 0.001 near.
  EXPECT_GT(farSum / kSeeds, 0.6);
  EXPECT_LT(nearMax, 0.1);
}

TEST_F(AprilTagTest, TagNearTheImageBorderIsDroppedAndCounted) {
  AprilTagOptions o;
  o.borderMarginPx = 10;
  make(o);
  // Shift the tag so that its left corners sit ~4 px from the left border.
  Pose pose = tagPoseFacing(0.5, {});
  const double halfPx = 0.025 * camera_.fx / 0.5;
  pose.positionM.x() = (4 + halfPx - camera_.cx) * 0.5 / camera_.fx;
  const TargetObservation obs = run(renderTags({tagAt(7, pose)}, camera_));
  EXPECT_FALSE(obs.found);
  EXPECT_GE(detector_->counters().rejectedBorder, 1u);
  EXPECT_EQ(detector_->counters().detections, 0u);
  // The same tag well inside is found and not counted as a border rejection.
  const uint64_t before = detector_->counters().rejectedBorder;
  pose.positionM.x() = 0;
  EXPECT_TRUE(run(renderTags({tagAt(7, pose)}, camera_)).found);
  EXPECT_EQ(detector_->counters().rejectedBorder, before);
}

TEST_F(AprilTagTest, DecisionMarginFilterDropsAndCounts) {
  AprilTagOptions o;
  o.minDecisionMargin = 1e6;
  make(o);
  EXPECT_FALSE(run(renderTags({tagAt(7, tagPoseFacing(0.5, {}))}, camera_)).found);
  EXPECT_GE(detector_->counters().rejectedMargin, 1u);
}

TEST_F(AprilTagTest, UnconfiguredIdIsReportedOnceAndCountedEveryTime) {
  AprilTagOptions o;
  o.trackingMode = false;
  make(o);
  Pose a = tagPoseFacing(0.6, {});
  a.positionM.x() = -0.06;
  Pose b = a;
  b.positionM.x() = 0.06;
  const cv::Mat image = renderTags({tagAt(7, a), tagAt(11, b)}, camera_);
  int ids[8] = {};
  for (int f = 0; f < 3; ++f) {
    EXPECT_TRUE(run(image).found);
    const int n = detector_->takeNewUnconfiguredIds(ids, 8);
    if (f == 0) {
      ASSERT_EQ(n, 1);
      EXPECT_EQ(ids[0], 11);
    } else {
      EXPECT_EQ(n, 0) << "frame " << f;
    }
  }
  EXPECT_EQ(detector_->counters().unconfigured, 3u);
  EXPECT_EQ(detector_->counters().detections, 3u);
}

// Two tag targets sharing one detector through a Tracker: each frame is detected once (each
// frame's two configured detections are counted once, not once per target).
TEST(AprilTagSharingTest, AFrameIsDetectedOnceForAllTargetsOfTheDetector) {
  const CameraModel camera = hdCamera();
  AprilTagOptions o;
  o.trackingMode = false;
  std::string error;
  auto detector = AprilTagDetector::create(o, &error);
  ASSERT_NE(detector, nullptr) << error;
  std::vector<std::unique_ptr<TargetTracker>> targets;
  targets.push_back(makeAprilTagTracker(1, detector, 7, 0.05, &error));
  targets.push_back(makeAprilTagTracker(2, detector, 11, 0.05, &error));
  auto dut = Tracker::create(camera, std::move(targets), &error);
  ASSERT_NE(dut, nullptr) << error;
  Pose a = tagPoseFacing(0.6, {});
  a.positionM.x() = -0.06;
  Pose b = a;
  b.positionM.x() = 0.06;
  const cv::Mat image = renderTags({tagAt(7, a), tagAt(11, b)}, camera);
  FrameView view;
  view.data = image.data;
  view.width = image.cols;
  view.height = image.rows;
  view.strideBytes = static_cast<int>(image.step[0]);
  view.sizeBytes = image.total();
  view.format = PixelFormat::kGray8;
  TrackResult result;
  constexpr int kFrames = 4;
  for (int f = 0; f < kFrames; ++f) {
    ASSERT_EQ(dut->process(view, result), 0);
    ASSERT_EQ(result.count, 2u);
    EXPECT_TRUE(result.targets[0].found);
    EXPECT_TRUE(result.targets[1].found);
    EXPECT_EQ(result.targets[1].tagIds[0], 11);
  }
  EXPECT_EQ(detector->counters().detections, 2u * kFrames);
}

// A budget no detection can meet: a frame it overruns is answered as pending, with no pose, and
// the late result seeds a later frame, which finds the tag by refining it locally. (Whether the
// very first frame overruns depends on the scheduler; a zero budget makes it all but certain, so
// the test looks for one pending frame in a few fresh tries.)
TEST_F(AprilTagTest, OverrunningDetectionIsPendingAndSeedsALaterFrame) {
  AprilTagOptions o;
  o.detectBudgetMs = 1e-6;
  o.trackingMode = false;
  const Pose pose = tagPoseFacing(0.5, {0.1, 0.2, 0.3});
  const cv::Mat image = renderTags({tagAt(7, pose)}, camera_);
  int pendingSeen = 0;
  for (int attempt = 0; attempt < 3; ++attempt) {
    make(o);
    const TargetObservation first = run(image);
    if (!first.found) {
      EXPECT_NE(first.flags & obsflags::kSearchPending, 0u);
      ++pendingSeen;
    }
    bool found = first.found;
    for (int f = 0; f < 50 && !found; ++f) {
      // Gives the worker time to finish: orders the events, measures nothing.
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      const TargetObservation obs = run(image);
      found = obs.found;
      if (found) {
        EXPECT_EQ(obs.flags & obsflags::kSearchPending, 0u);
        EXPECT_LT(positionErrorM(obs.pose, pose), 0.001);
      } else {
        EXPECT_NE(obs.flags & obsflags::kSearchPending, 0u);
      }
    }
    EXPECT_TRUE(found);
  }
  EXPECT_GE(pendingSeen, 1);
}

// Background detection (the daemon's mode). The worker is held where a test must show what a
// frame does while a detection is outstanding: a frame that waited for it would never return.
FrameView grayView(const cv::Mat& image) {
  FrameView view;
  view.data = image.data;
  view.width = image.cols;
  view.height = image.rows;
  view.strideBytes = static_cast<int>(image.step[0]);
  view.sizeBytes = image.total();
  view.format = PixelFormat::kGray8;
  return view;
}

// A tracked tag is published on every frame while the detection another target asked for (tag
// 11, not in view, acquiring) is queued and cannot run; its result is collected later.
TEST(AprilTagBackgroundTest, TrackedFramesDoNotWaitForAnOutstandingDetection) {
  const CameraModel camera = hdCamera();
  AprilTagOptions o;
  o.background = true;
  std::string error;
  auto detector = AprilTagDetector::create(o, &error);
  ASSERT_NE(detector, nullptr) << error;
  std::vector<std::unique_ptr<TargetTracker>> targets;
  targets.push_back(makeAprilTagTracker(1, detector, 7, 0.05, &error));
  targets.push_back(makeAprilTagTracker(2, detector, 11, 0.05, &error));
  auto dut = Tracker::create(camera, std::move(targets), &error);
  ASSERT_NE(dut, nullptr) << error;
  auto& search = *detector->impl().search;
  const Pose pose = tagPoseFacing(0.6, {0.1, -0.1, 0.2});
  const cv::Mat image = renderTags({tagAt(7, pose)}, camera);
  TrackResult result;
  // Acquisition: frame 1 queues the detection and gets no pose; once it has run, frame 2
  // refines its corners and finds the tag.
  ASSERT_EQ(dut->process(grayView(image), result), 0);
  EXPECT_FALSE(result.targets[0].found);
  EXPECT_NE(result.targets[0].flags & obsflags::kSearchPending, 0u);
  search.wait();
  ASSERT_EQ(dut->process(grayView(image), result), 0);
  ASSERT_TRUE(result.targets[0].found);
  search.wait();  // frame 2 queued one too (tag 11 is still wanted)

  search.hold(true);
  ASSERT_EQ(dut->process(grayView(image), result), 0);  // collects it, queues its own
  const uint64_t run = detector->counters().fullDetections;
  EXPECT_EQ(run, 2u);
  for (int f = 0; f < 5; ++f) {
    ASSERT_EQ(dut->process(grayView(image), result), 0);
    EXPECT_TRUE(result.targets[0].found) << f;
    EXPECT_NE(result.targets[0].flags & obsflags::kTracked, 0u) << f;
    EXPECT_LT(positionErrorM(result.targets[0].pose, pose), 0.001);
    EXPECT_FALSE(result.targets[1].found);
    EXPECT_TRUE(search.busy()) << "tag 11's detection is queued, held";
  }
  EXPECT_EQ(detector->counters().fullDetections, run);
  search.hold(false);
  search.wait();
  ASSERT_EQ(dut->process(grayView(image), result), 0);
  EXPECT_TRUE(result.targets[0].found);
  EXPECT_EQ(detector->counters().fullDetections, run + 1);  // collected by the next frame
}

// A detection of frame k used in frame k + m is a prediction: the tag has moved since, and the
// pose published is where frame k + m shows it, not where frame k did.
TEST(AprilTagBackgroundTest, ALateDetectionIsRefinedOnTheFrameThatUsesIt) {
  const CameraModel camera = hdCamera();
  AprilTagOptions o;
  o.background = true;
  o.trackingMode = false;  // every frame acquires: the late detection is the only source
  std::string error;
  auto detector = AprilTagDetector::create(o, &error);
  ASSERT_NE(detector, nullptr) << error;
  auto dut = makeAprilTagTracker(3, detector, 7, 0.05, &error);
  ASSERT_NE(dut, nullptr) << error;
  auto& search = *detector->impl().search;
  const Pose early = tagPoseFacing(0.5, {0.1, 0.2, 0.3});
  Pose late = early;
  late.positionM += Eigen::Vector3d(0.002, -0.0015, 0.003);  // ~5 px across the image
  const cv::Mat earlyImage = renderTags({tagAt(7, early)}, camera);
  const cv::Mat lateImage = renderTags({tagAt(7, late)}, camera);
  TargetObservation obs;
  search.hold(true);
  dut->process(earlyImage, camera, obs);  // frame 1: its detection queued
  EXPECT_FALSE(obs.found);
  dut->process(earlyImage, camera, obs);  // frame 2: still outstanding
  EXPECT_FALSE(obs.found);
  EXPECT_NE(obs.flags & obsflags::kSearchPending, 0u);
  search.hold(false);
  search.wait();
  search.hold(true);  // frame 3 queues its own detection: it must not be the one used
  dut->process(lateImage, camera, obs);
  ASSERT_TRUE(obs.found);
  EXPECT_EQ(detector->counters().fullDetections, 1u);
  EXPECT_LT(positionErrorM(obs.pose, late), 0.001);
  EXPECT_GT(positionErrorM(obs.pose, early), 0.003);
  search.hold(false);
}

int64_t gFakeNowUs = 0;
int64_t fakeNowUs() { return gFakeNowUs; }

// The CPU budget, on a clock that stands still: after one detection the share is spent, every
// frame that wants one is refused and counted (once per frame, whatever the number of targets),
// and detection resumes when the clock has earned the cost back.
TEST(AprilTagBackgroundTest, SpentBudgetSkipsDetectionsAndCountsThem) {
  const CameraModel camera = hdCamera();
  AprilTagOptions o;
  o.background = true;
  // A bucket of 25 us of CPU: any detection of a 1080p frame costs more.
  o.maxCpuShare = 1e-4;
  std::string error;
  auto detector = AprilTagDetector::create(o, &error);
  ASSERT_NE(detector, nullptr) << error;
  detector->impl().nowUs = &fakeNowUs;
  gFakeNowUs = 1000000;
  std::vector<std::unique_ptr<TargetTracker>> targets;
  targets.push_back(makeAprilTagTracker(1, detector, 7, 0.05, &error));
  targets.push_back(makeAprilTagTracker(2, detector, 11, 0.05, &error));
  auto dut = Tracker::create(camera, std::move(targets), &error);
  ASSERT_NE(dut, nullptr) << error;
  auto& search = *detector->impl().search;
  const cv::Mat blank(camera.height, camera.width, CV_8UC1, cv::Scalar(128));
  TrackResult result;
  ASSERT_EQ(dut->process(grayView(blank), result), 0);
  search.wait();
  for (int f = 0; f < 4; ++f) {
    ASSERT_EQ(dut->process(grayView(blank), result), 0);
    EXPECT_FALSE(search.busy()) << "refused: nothing queued";
  }
  AprilTagCounters c = detector->counters();
  EXPECT_EQ(c.fullDetections, 1u);
  EXPECT_EQ(c.skippedForBudget, 4u);
  EXPECT_GT(c.detectionCpuUs, 25);
  // Earned back: share x time >= the cost (and a full bucket).
  gFakeNowUs += c.detectionCpuUs * 10000 + 10000000;
  ASSERT_EQ(dut->process(grayView(blank), result), 0);
  search.wait();
  ASSERT_EQ(dut->process(grayView(blank), result), 0);
  c = detector->counters();
  EXPECT_EQ(c.fullDetections, 2u);
  EXPECT_EQ(c.skippedForBudget, 5u);  // the frame after: spent again
}

// The tag presets' accuracy targets, reduced: a 50 mm tag36h11 at 1 m and at 2 m (23 px across),
// sensor noise sigma 2, 12 poses tilted up to ~35 degrees, each seen in 3 frames of slow motion
// (the first by full detection, the others tracked). Found in every frame (at 2 m with
// decimate 1); position RMS at most 1 mm at 1 m. The figures are printed for docs/ACCURACY.md.
TEST(AprilTagAccuracyTest, FiftyMillimetreTagAtOneAndTwoMetres) {
  const CameraModel camera = hdCamera();
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> tilt(-0.6, 0.6);
  std::uniform_real_distribution<double> roll(-3.1, 3.1);
  for (double distance : {1.0, 2.0}) {
    std::string error;
    AprilTagOptions o;
    // At 23 px libapriltag on the half-resolution image misses some acquisitions (seen here: 2
    // of 12 poses at decimate 2); at full resolution it finds them.
    o.decimate = distance > 1.5 ? 1.0 : 2.0;
    auto detector = AprilTagDetector::create(o, &error);
    auto dut = makeAprilTagTracker(1, detector, 7, 0.05, &error);
    ASSERT_NE(dut, nullptr) << error;
    int frames = 0, found = 0, tracked = 0;
    double pos2 = 0, ang2 = 0, full2 = 0;
    int fullCount = 0;
    test::TagImageOptions noisy;
    noisy.noiseSigma = 2;
    for (int p = 0; p < 12; ++p) {
      dut->reset();
      const RollPitchYaw a{roll(rng), tilt(rng), tilt(rng)};
      for (int f = 0; f < 3; ++f) {
        Pose truth = tagPoseFacing(distance, a);
        truth.positionM.x() += 0.002 * f;
        noisy.seed = static_cast<uint64_t>(1000 * distance + 10 * p + f);
        TargetObservation obs;
        dut->process(renderTags({tagAt(7, truth)}, camera, noisy), camera, obs);
        ++frames;
        if (!obs.found) continue;
        ++found;
        const double e = positionErrorM(obs.pose, truth);
        pos2 += e * e;
        ang2 += std::pow(angleErrorDeg(obs.pose, truth), 2);
        if (obs.flags & obsflags::kTracked) {
          ++tracked;
        } else {
          full2 += e * e;
          ++fullCount;
        }
      }
    }
    const double rmsMm = 1000 * std::sqrt(pos2 / std::max(found, 1));
    std::printf(
        "%.0f m, decimate %.0f: found %d/%d (%d tracked), position RMS %.3f mm (full detection "
        "only "
        "%.3f mm), angle RMS %.3f deg\n",
        distance, o.decimate, found, frames, tracked, rmsMm,
        1000 * std::sqrt(full2 / std::max(fullCount, 1)), std::sqrt(ang2 / std::max(found, 1)));
    EXPECT_EQ(found, frames) << distance << " m";
    if (distance == 1.0) {
      EXPECT_LE(rmsMm, 1.0);
    }
  }
}

// Zero false detections: noise, clutter (random squares, quads and random bit grids inside black
// borders, the look of a tag) and blank frames, 100 of each (640x480 to keep the suite short).
TEST(AprilTagFalseDetectionTest, NoDetectionsInNoiseClutterOrBlankFrames) {
  AprilTagOptions o;
  o.minWhiteBlackDiff = 15;
  std::string error;
  auto detector = AprilTagDetector::create(o, &error);
  ASSERT_NE(detector, nullptr) << error;
  auto dut = makeAprilTagTracker(1, detector, 0, 0.05, &error);
  ASSERT_NE(dut, nullptr) << error;
  const CameraModel camera = CameraModel::fromVerticalFov(640, 480, 60);
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> grey(0, 255);
  std::uniform_real_distribution<double> unit(0, 1);
  int found = 0;
  for (int f = 0; f < 300; ++f) {
    cv::Mat image(480, 640, CV_8UC1);
    const int kind = f % 3;
    if (kind == 0) {
      cv::randu(image, 0, 256);
      if (f % 2 == 0) cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0 + unit(rng) * 2);
    } else if (kind == 1) {
      image.setTo(grey(rng));
      for (int s = 0; s < 60; ++s) {
        cv::Point pts[4];
        const cv::Point c(static_cast<int>(unit(rng) * 640), static_cast<int>(unit(rng) * 480));
        const double r = 5 + unit(rng) * 60;
        const double a0 = unit(rng) * 6.3;
        for (int k = 0; k < 4; ++k) {
          const double a = a0 + k * 1.5708 + (unit(rng) - 0.5) * 0.6;
          pts[k] =
              c + cv::Point(static_cast<int>(r * std::cos(a)), static_cast<int>(r * std::sin(a)));
        }
        cv::fillConvexPoly(image, pts, 4, cv::Scalar(grey(rng)));
      }
      // Tag-like grids: a black border around random bits.
      for (int s = 0; s < 6; ++s) {
        const int cell = 3 + static_cast<int>(unit(rng) * 8);
        const int x0 = static_cast<int>(unit(rng) * (640 - 10 * cell));
        const int y0 = static_cast<int>(unit(rng) * (480 - 10 * cell));
        cv::rectangle(image, cv::Rect(x0, y0, 10 * cell, 10 * cell), cv::Scalar(230), cv::FILLED);
        cv::rectangle(image, cv::Rect(x0 + cell, y0 + cell, 8 * cell, 8 * cell), cv::Scalar(20),
                      cv::FILLED);
        for (int by = 0; by < 6; ++by)
          for (int bx = 0; bx < 6; ++bx)
            if (unit(rng) < 0.5)
              cv::rectangle(image, cv::Rect(x0 + (2 + bx) * cell, y0 + (2 + by) * cell, cell, cell),
                            cv::Scalar(230), cv::FILLED);
      }
      cv::Mat noise(image.size(), CV_8SC1);
      cv::randn(noise, 0, 3);
      cv::add(image, noise, image, cv::noArray(), CV_8U);
    } else {
      image.setTo(grey(rng));
    }
    TargetObservation obs;
    dut->process(image, camera, obs);
    found += obs.found;
  }
  const AprilTagCounters c = detector->counters();
  EXPECT_EQ(found, 0);
  EXPECT_EQ(c.detections + c.unconfigured, 0u);
  std::printf("300 frames: %lu rejected by margin, %lu by Hamming, %lu at the border\n",
              static_cast<unsigned long>(c.rejectedMargin),
              static_cast<unsigned long>(c.rejectedHamming),
              static_cast<unsigned long>(c.rejectedBorder));
}

// A defocused camera spreads each edge over a few pixels. The edge fit reads the two grey levels
// at the ends of its window; with the window a quarter pixel off the edge the two ends have not
// levelled off equally, and before the window was re-centred on the edge this put corners
// 0.04 px (sigma 0.7) to 0.09 px (sigma 1.0) off, which at 1 m is a millimetre in depth.
TEST(AprilTagEdgeTest, EdgeFitIsUnbiasedUnderDefocus) {
  const CameraModel camera = hdCamera();
  const auto family = TagFamilyHandle::create(TagFamily::kTag36h11);
  ASSERT_NE(family, nullptr);
  std::array<Eigen::Vector3d, 4> pts;
  for (int k = 0; k < 4; ++k) pts[static_cast<std::size_t>(k)] = tagCorner(k, 0.05);
  test::TagImageOptions options;
  options.supersample = 32;  // edges exact to ~1/64 px
  for (double sigma : {0.0, 0.7, 1.0}) {
    double sum2 = 0;
    int n = 0;
    double sizeError = 0;
    constexpr int kPoses = 12;
    for (int i = 0; i < kPoses; ++i) {
      // 50 mm at 1 m (47 px across), moved by fractions of a pixel and rolled a little.
      Pose pose = tagPoseFacing(1.0, {(i % 4) * 3.0 * kDeg, 0, 0});
      pose.positionM += Eigen::Vector3d(0.00013 * i, 0.00007 * i, 0);
      cv::Mat image = renderTags({tagAt(0, pose)}, camera, options);
      if (sigma > 0) cv::GaussianBlur(image, image, cv::Size(), sigma, sigma);
      std::array<Eigen::Vector2d, 4> truth;
      ASSERT_TRUE(projectTagCorners(camera, pose, pts, truth));
      std::array<Eigen::Vector2d, 4> seed = truth;
      for (Eigen::Vector2d& c : seed) c += Eigen::Vector2d(0.3, -0.2);
      std::array<Eigen::Vector2d, 4> refined;
      ASSERT_TRUE(refineTagCorners(image, *family, seed, 4.0, refined)) << sigma << " " << i;
      for (std::size_t k = 0; k < 4; ++k) {
        sum2 += (refined[k] - truth[k]).squaredNorm();
        ++n;
        sizeError +=
            ((refined[(k + 1) & 3] - refined[k]).norm() - (truth[(k + 1) & 3] - truth[k]).norm()) /
            4;
      }
    }
    const double rms = std::sqrt(sum2 / n);
    std::printf("figures: defocus sigma %.1f px: corner RMS %.4f px, mean side error %+.4f px\n",
                sigma, rms, sizeError / kPoses);
    EXPECT_LT(rms, 0.015) << "sigma " << sigma;
    EXPECT_LT(std::abs(sizeError / kPoses), 0.015) << "sigma " << sigma;
  }
}

}  // namespace
}  // namespace edgetrack
