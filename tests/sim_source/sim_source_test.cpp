// SPDX-License-Identifier: Apache-2.0
// Tests of the synthetic frame source: configuration, frame ring, ground truth and pacing.
#include "sim_source/sim_source.h"

#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>

#include <set>

#include "common/clock.h"
#include "tests/sim_source/tag_detect.h"

namespace edgetrack {
namespace {

// Small frames keep the tests fast; the renderer's own tests use full HD.
SimSource::Config smallConfig() {
  SimSource::Config config;
  config.camera = CameraModel::fromVerticalFov(320, 240, 60.0);
  config.realtime = false;
  ScriptedTrajectoryParams params;
  params.pivotInTargetM = checkerboardCentreM(CheckerboardPattern{});
  SimSource::Target target;
  target.id = 3;
  target.trajectory = std::make_shared<ScriptedTrajectory>(params);
  config.targets.push_back(target);
  return config;
}

class SimSourceTest : public ::testing::Test {
 protected:
  void make(SimSource::Config config) {
    std::string error;
    dut_ = SimSource::create(std::move(config), &error);
    ASSERT_NE(dut_, nullptr) << error;
    ASSERT_EQ(dut_->start(), 0) << dut_->lastError();
  }
  std::unique_ptr<SimSource> dut_;
};

TEST(SimSourceConfigTest, DefaultCameraIsThePrototypes) {
  const SimSource::Config config;
  EXPECT_EQ(config.camera.width, 1920);
  EXPECT_EQ(config.camera.height, 1080);
  EXPECT_NEAR(config.camera.fy, 935.307, 1e-3);
  EXPECT_DOUBLE_EQ(config.camera.fx, config.camera.fy);
  EXPECT_DOUBLE_EQ(config.camera.cx, 959.5);
  EXPECT_DOUBLE_EQ(config.camera.cy, 539.5);
  EXPECT_FALSE(config.camera.hasDistortion());
  EXPECT_DOUBLE_EQ(config.fps, 30);
}

TEST(SimSourceConfigTest, RejectsZeroSizeCamera) {
  SimSource::Config config = smallConfig();
  config.camera.width = 0;
  std::string error;
  EXPECT_EQ(SimSource::create(config, &error), nullptr);
  EXPECT_NE(error.find("image_width"), std::string::npos) << error;
}

TEST(SimSourceConfigTest, RejectsBadTargets) {
  std::string error;
  SimSource::Config config = smallConfig();
  config.targets[0].trajectory = nullptr;
  EXPECT_EQ(SimSource::create(config, &error), nullptr);
  EXPECT_NE(error.find("trajectory"), std::string::npos) << error;

  config = smallConfig();
  config.targets.push_back(config.targets[0]);
  EXPECT_EQ(SimSource::create(config, &error), nullptr);
  EXPECT_NE(error.find("twice"), std::string::npos) << error;

  config = smallConfig();
  config.targets.resize(kMaxTargets + 1, config.targets[0]);
  EXPECT_EQ(SimSource::create(config, &error), nullptr);

  config = smallConfig();
  config.targets[0].board.squareSizeM = 0;
  EXPECT_EQ(SimSource::create(config, &error), nullptr);
  EXPECT_NE(error.find("squareSizeM"), std::string::npos) << error;
}

TEST(SimSourceConfigTest, RejectsBadStreamSettings) {
  std::string error;
  SimSource::Config config = smallConfig();
  config.fps = 0;
  EXPECT_EQ(SimSource::create(config, &error), nullptr);
  config = smallConfig();
  config.format = PixelFormat::kMjpeg;
  EXPECT_EQ(SimSource::create(config, &error), nullptr);
  config = smallConfig();
  config.bufferCount = 1;
  EXPECT_EQ(SimSource::create(config, &error), nullptr);
  EXPECT_NE(error.find("bufferCount"), std::string::npos) << error;
}

TEST_F(SimSourceTest, DequeueBeforeStartOrAfterStopIsEpipe) {
  std::string error;
  auto idle = SimSource::create(smallConfig(), &error);
  ASSERT_NE(idle, nullptr);
  FrameView frame;
  EXPECT_EQ(idle->dequeue(frame, 0), -EPIPE);
  make(smallConfig());
  dut_->stop();
  dut_->stop();  // twice is fine
  EXPECT_EQ(dut_->dequeue(frame, 0), -EPIPE);
}

TEST_F(SimSourceTest, ReportsInfo) {
  make(smallConfig());
  const SourceInfo info = dut_->info();
  EXPECT_EQ(info.width, 320);
  EXPECT_EQ(info.height, 240);
  EXPECT_EQ(info.format, PixelFormat::kGray8);
  EXPECT_DOUBLE_EQ(info.nominalFps, 30);
  EXPECT_STREQ(dut_->describe(), "sim");
  EXPECT_EQ(dut_->start(), -EBUSY);
}

TEST_F(SimSourceTest, FrameShowsTheTarget) {
  make(smallConfig());
  FrameView frame;
  ASSERT_EQ(dut_->dequeue(frame, -1), 0) << dut_->lastError();
  ASSERT_TRUE(frame.valid());
  EXPECT_EQ(frame.strideBytes, 320);
  EXPECT_EQ(frame.sizeBytes, 320u * 240u);
  int dark = 0;
  int bright = 0;
  for (std::size_t i = 0; i < frame.sizeBytes; ++i) {
    dark += frame.data[i] < 40;
    bright += frame.data[i] > 200;
  }
  EXPECT_GT(dark, 100);
  EXPECT_GT(bright, 100);
  dut_->requeue(frame);
}

TEST_F(SimSourceTest, RgbFramesHaveThreeBytesPerPixel) {
  SimSource::Config config = smallConfig();
  config.format = PixelFormat::kRgb8;
  make(config);
  FrameView frame;
  ASSERT_EQ(dut_->dequeue(frame, -1), 0) << dut_->lastError();
  EXPECT_EQ(frame.format, PixelFormat::kRgb8);
  EXPECT_EQ(frame.strideBytes, 960);
  dut_->requeue(frame);
}

TEST_F(SimSourceTest, GroundTruthIsTheTrajectoryPoseAtSequenceOverFps) {
  SimSource::Config config = smallConfig();
  const auto trajectory = config.targets[0].trajectory;
  make(config);
  for (int i = 0; i < 5; ++i) {
    FrameView frame;
    ASSERT_EQ(dut_->dequeue(frame, -1), 0);
    ASSERT_NE(frame.truth, nullptr);
    ASSERT_EQ(frame.truth->count, 1u);
    const TruthPose* truth = frame.truth->find(3);
    ASSERT_NE(truth, nullptr);
    const Pose expected = trajectory->at(static_cast<double>(frame.sequence) / 30.0);
    EXPECT_EQ(truth->pose.positionM, expected.positionM);
    EXPECT_EQ(truth->pose.orientation.coeffs(), expected.orientation.coeffs());
    dut_->requeue(frame);
  }
}

TEST_F(SimSourceTest, MonotonicTimeBaseExposesOnTheClocksGridAndShowsThatInstant) {
  SimSource::Config config = smallConfig();
  config.realtime = true;
  config.fps = 50;
  config.monotonicTimeBase = true;
  const auto trajectory = config.targets[0].trajectory;
  make(config);
  for (int i = 0; i < 3; ++i) {
    FrameView frame;
    ASSERT_EQ(dut_->dequeue(frame, -1), 0) << dut_->lastError();
    // On the grid k / fps of CLOCK_MONOTONIC (20 ms here), whenever the source started.
    const double k = static_cast<double>(frame.exposureUtime) * 50 / 1e6;
    EXPECT_NEAR(k, std::round(k), 1e-4) << frame.exposureUtime;
    const Pose expected = trajectory->at(static_cast<double>(frame.exposureUtime) * 1e-6);
    const TruthPose* truth = frame.truth->find(3);
    ASSERT_NE(truth, nullptr);
    EXPECT_EQ(truth->pose.positionM, expected.positionM);
    dut_->requeue(frame);
  }
}

TEST_F(SimSourceTest, AHiddenTargetIsNotDrawnButKeepsItsTruth) {
  SimSource::Config config = smallConfig();
  config.background = Background::flat(0.5f, 0.5f, 0.5f);
  config.targets[0].hiddenFromS = 0.0;
  config.targets[0].hiddenToS = 0.05;  // frame 0 of 30 fps; frame 2 (t = 0.067 s) is shown
  make(config);
  for (int i = 0; i < 3; ++i) {
    FrameView frame;
    ASSERT_EQ(dut_->dequeue(frame, -1), 0) << dut_->lastError();
    int dark = 0;
    for (std::size_t p = 0; p < frame.sizeBytes; ++p) dark += frame.data[p] < 40;
    ASSERT_NE(frame.truth->find(3), nullptr);
    if (frame.sequence < 2) {
      EXPECT_EQ(dark, 0) << "frame " << frame.sequence;
    } else {
      EXPECT_GT(dark, 100) << "frame " << frame.sequence;
    }
    dut_->requeue(frame);
  }
}

TEST_F(SimSourceTest, SequenceNumbersAreContiguousAndTimesOrdered) {
  make(smallConfig());
  for (uint64_t expected = 0; expected < 6; ++expected) {
    FrameView frame;
    ASSERT_EQ(dut_->dequeue(frame, -1), 0);
    EXPECT_EQ(frame.sequence, expected);
    EXPECT_LE(frame.exposureUtime, frame.availableUtime);
    dut_->requeue(frame);
  }
  EXPECT_EQ(dut_->counters().delivered, 6u);
  EXPECT_EQ(dut_->counters().dropped, 0u);
}

TEST_F(SimSourceTest, EndsWithEpipeAfterTheFrameLimit) {
  SimSource::Config config = smallConfig();
  config.frameLimit = 3;
  make(config);
  FrameView frame;
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(dut_->dequeue(frame, -1), 0);
    dut_->requeue(frame);
  }
  EXPECT_EQ(dut_->dequeue(frame, -1), -EPIPE);
  EXPECT_EQ(dut_->dequeue(frame, -1), -EPIPE);
}

TEST_F(SimSourceTest, RefusesMoreThanMaxOutstandingUntilARequeue) {
  SimSource::Config config = smallConfig();
  config.bufferCount = 3;
  make(config);
  ASSERT_EQ(dut_->maxOutstanding(), 2);
  FrameView a;
  FrameView b;
  FrameView c;
  ASSERT_EQ(dut_->dequeue(a, -1), 0);
  ASSERT_EQ(dut_->dequeue(b, -1), 0);
  EXPECT_NE(a.slot, b.slot);
  EXPECT_NE(a.data, b.data);
  EXPECT_EQ(dut_->dequeue(c, -1), -EBUSY);
  dut_->requeue(a);
  ASSERT_EQ(dut_->dequeue(c, -1), 0);
  // A stale view (already returned) frees nothing.
  dut_->requeue(a);
  EXPECT_EQ(dut_->dequeue(a, -1), -EBUSY);
  // b is untouched by the frames rendered after it.
  EXPECT_EQ(b.truth->targets[0].pose.positionM,
            dut_->config().targets[0].trajectory->at(b.sequence / 30.0).positionM);
  dut_->requeue(b);
  dut_->requeue(c);
}

TEST_F(SimSourceTest, RestartBeginsAFreshStream) {
  make(smallConfig());
  FrameView frame;
  ASSERT_EQ(dut_->dequeue(frame, -1), 0);
  dut_->stop();
  ASSERT_EQ(dut_->start(), 0);
  dut_->requeue(frame);  // from the old stream: ignored
  ASSERT_EQ(dut_->dequeue(frame, -1), 0);
  EXPECT_EQ(frame.sequence, 0u);
  dut_->requeue(frame);
}

TEST_F(SimSourceTest, RealtimePacesFramesToFps) {
  SimSource::Config config = smallConfig();
  config.realtime = true;
  config.fps = 50;  // 20 ms apart; a 320x240 frame renders in a few ms once warm
  make(config);
  FrameView frame;
  ASSERT_EQ(dut_->dequeue(frame, -1), 0);  // the first render compiles shaders: maybe slow
  dut_->requeue(frame);
  const FrameView first = frame;
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(dut_->dequeue(frame, -1), 0);
    // Exposures sit exactly on the nominal slots and no frame is ready before its slot.
    EXPECT_EQ(frame.exposureUtime - first.exposureUtime,
              static_cast<int64_t>(frame.sequence - first.sequence) * 20000);
    EXPECT_GE(frame.availableUtime, frame.exposureUtime);
    dut_->requeue(frame);
  }
  // Slots missed while the caller was slow show as sequence gaps, counted as drops.
  EXPECT_EQ(dut_->counters().dropped + dut_->counters().delivered, frame.sequence + 1);
}

TEST_F(SimSourceTest, RealtimeReturnsEagainWhenTheNextFrameIsNotDueInTime) {
  SimSource::Config config = smallConfig();
  config.realtime = true;
  config.fps = 2;  // the next frame is due 500 ms after the first
  make(config);
  FrameView frame;
  ASSERT_EQ(dut_->dequeue(frame, 1000), 0);
  dut_->requeue(frame);
  const int64_t before = monotonicUtime();
  EXPECT_EQ(dut_->dequeue(frame, 20), -EAGAIN);
  const int64_t waited = monotonicUtime() - before;
  EXPECT_GE(waited, 19000);
  EXPECT_LT(waited, 400000);
  EXPECT_EQ(dut_->dequeue(frame, 0), -EAGAIN);
}

TEST(SimSourceConfigTest, RejectsBadTagsAndLayouts) {
  std::string error;
  SimSource::Config config = smallConfig();
  config.targets[0].kind = SimSource::TargetKind::kAprilTag;
  config.targets[0].tag.tagId = 600;
  EXPECT_EQ(SimSource::create(config, &error), nullptr);
  EXPECT_NE(error.find("tagId"), std::string::npos) << error;
  config.targets[0].tag.tagId = -1;  // blank paper is for cube faces, not a tracked tag
  EXPECT_EQ(SimSource::create(config, &error), nullptr);

  config = smallConfig();
  config.targets[0].kind = SimSource::TargetKind::kTaggedObject;
  config.targets[0].layout = cubeLayout("cube", TagFamily::kTag36h11, 0.05, 0.04, 0);
  config.targets[0].layout.tags[3].tagToObject.positionM.x() += 0.01;
  EXPECT_EQ(SimSource::create(config, &error), nullptr);
  EXPECT_NE(error.find("not centred on a face"), std::string::npos) << error;

  // Six cubes are 36 planar targets, more than a scene draws.
  config = smallConfig();
  config.targets.clear();
  for (uint16_t id = 0; id < 6; ++id) {
    SimSource::Target t = smallConfig().targets[0];
    t.id = id;
    t.kind = SimSource::TargetKind::kTaggedObject;
    t.layout = cubeLayout("cube", TagFamily::kTag36h11, 0.05, 0.04, 6 * id);
    config.targets.push_back(t);
  }
  EXPECT_EQ(SimSource::create(config, &error), nullptr);
  EXPECT_NE(error.find("planar targets"), std::string::npos) << error;
  config.targets.pop_back();
  EXPECT_NE(SimSource::create(config, &error), nullptr) << error;
}

TEST_F(SimSourceTest, TagsAndTaggedObjectsAreRenderedWithTheirFramesAsTruth) {
  SimSource::Config config = smallConfig();
  config.camera = CameraModel::fromVerticalFov(640, 480, 60.0);
  config.targets.clear();
  Pose tagPose;
  tagPose.positionM = Eigen::Vector3d(-0.04, 0.0, 0.25);
  SimSource::Target tag;
  tag.id = 5;
  tag.kind = SimSource::TargetKind::kAprilTag;
  tag.tag = {TagFamily::kTag36h11, 21, 0.04, 0.06};
  tag.trajectory = std::make_shared<StaticTrajectory>(tagPose);
  config.targets.push_back(tag);
  Pose cubePose;
  cubePose.positionM = Eigen::Vector3d(0.05, 0.0, 0.25);
  cubePose.orientation = orientationFromRollPitchYaw({.pitchRad = 0.3, .yawRad = 0.4});
  SimSource::Target object;
  object.id = 6;
  object.kind = SimSource::TargetKind::kTaggedObject;
  object.layout = cubeLayout("cube", TagFamily::kTag36h11, 0.05, 0.04, 0);
  object.trajectory = std::make_shared<StaticTrajectory>(cubePose);
  config.targets.push_back(object);
  make(config);
  FrameView frame;
  ASSERT_EQ(dut_->dequeue(frame, -1), 0) << dut_->lastError();
  ASSERT_NE(frame.truth, nullptr);
  ASSERT_EQ(frame.truth->count, 2u);
  ASSERT_NE(frame.truth->find(5), nullptr);
  ASSERT_NE(frame.truth->find(6), nullptr);
  EXPECT_LT((frame.truth->find(5)->pose.positionM - tagPose.positionM).norm(), 1e-12);
  EXPECT_LT((frame.truth->find(6)->pose.positionM - cubePose.positionM).norm(), 1e-12);
  const auto found = testing::detectTags(frame.data, frame.width, frame.height, frame.strideBytes,
                                         TagFamily::kTag36h11);
  std::set<int> ids;
  for (const auto& d : found) ids.insert(d.id);
  EXPECT_TRUE(ids.count(21)) << "the single tag";
  // cubeLayout's ids run +x, -x, +y, -y, +z, -z: the camera looks along +z at the -z face.
  EXPECT_TRUE(ids.count(5)) << "the cube's face towards the camera";
  EXPECT_FALSE(ids.count(4)) << "the cube's face away from the camera";
  dut_->requeue(frame);
}

}  // namespace
}  // namespace edgetrack
