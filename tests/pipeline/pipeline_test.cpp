// SPDX-License-Identifier: Apache-2.0
// Tests of the daemon's pipeline: what reaches the wire, in which order, and what never does.
#include "pipeline/pipeline.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "capture/memory_source.h"
#include "common/clock.h"
#include "tracker/apriltag_internal.h"
#include "transport/recording_bus.h"

namespace edgetrack {
namespace {

constexpr int kWidth = 64;
constexpr int kHeight = 48;

// A target tracker whose answer the test sets.
class ScriptedTarget final : public TargetTracker {
 public:
  explicit ScriptedTarget(uint16_t id) : id_(id) {}
  uint16_t id() const override { return id_; }
  TargetKind kind() const override { return TargetKind::kCheckerboard; }
  void process(const cv::Mat&, const CameraModel&, TargetObservation& out) override {
    out = answer;
    out.targetId = id_;
  }
  void reset() override {}

  TargetObservation answer;

 private:
  uint16_t id_;
};

TargetObservation goodObservation() {
  TargetObservation o;
  o.found = true;
  o.pose.positionM = Eigen::Vector3d(0.01, -0.02, 0.3);
  o.pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()));
  o.reprojectionErrorPx = 0.05;
  o.cornerCount = 54;
  o.flags = obsflags::kFound | obsflags::kRefined;
  return o;
}

class PipelineTest : public ::testing::Test {
 protected:
  void build(int frames, int imageWidth = kWidth, bool withTruth = true,
             PipelineOptions options = {}) {
    MemorySource::Config sc;
    for (int i = 0; i < frames; ++i) {
      MemorySource::Image im;
      im.width = imageWidth;
      im.height = kHeight;
      im.strideBytes = imageWidth;
      im.pixels.assign(static_cast<std::size_t>(imageWidth) * kHeight, 128);
      if (withTruth) {
        im.truth.count = 1;
        im.truth.targets[0].targetId = 5;
        im.truth.targets[0].pose.positionM = Eigen::Vector3d(0, 0, 0.3 + 0.001 * i);
      }
      sc.images.push_back(std::move(im));
    }
    std::string error;
    source_ = MemorySource::create(std::move(sc), &error);
    ASSERT_NE(source_, nullptr) << error;
    ASSERT_EQ(source_->start(), 0);

    CameraModel camera = CameraModel::fromVerticalFov(kWidth, kHeight, 60);
    auto target = std::make_unique<ScriptedTarget>(5);
    target_ = target.get();
    target_->answer = goodObservation();
    std::vector<std::unique_ptr<TargetTracker>> targets;
    targets.push_back(std::move(target));
    tracker_ = Tracker::create(camera, std::move(targets), &error);
    ASSERT_NE(tracker_, nullptr) << error;

    publisher_ = std::make_unique<Publisher>(bus_, PublisherChannels{}, 3);
    options.cameraId = 3;
    options.maxReprojectionPx = 1.0;
    dut_ = std::make_unique<Pipeline>(*source_, *tracker_, *publisher_, options);
  }

  std::vector<lcmt_pose> poses() const {
    std::vector<lcmt_pose> out;
    for (const auto& m : bus_.messages()) {
      if (m.channel != "EDGETRACK_POSE") continue;
      lcmt_pose p;
      EXPECT_GE(p.decode(m.data.data(), 0, static_cast<int>(m.data.size())), 0);
      out.push_back(p);
    }
    return out;
  }

  lcmt_status lastStatus() const {
    lcmt_status s;
    for (const auto& m : bus_.messages()) {
      if (m.channel == "EDGETRACK_STATUS")
        s.decode(m.data.data(), 0, static_cast<int>(m.data.size()));
    }
    return s;
  }

  RecordingBus bus_;
  std::unique_ptr<MemorySource> source_;
  std::unique_ptr<Tracker> tracker_;
  std::unique_ptr<Publisher> publisher_;
  ScriptedTarget* target_ = nullptr;
  std::unique_ptr<Pipeline> dut_;
};

TEST_F(PipelineTest, PublishesTruthThenPoseWithEveryFieldCopied) {
  build(1);
  ASSERT_EQ(dut_->step(0), 0);
  ASSERT_EQ(bus_.messages().size(), 2u);
  EXPECT_EQ(bus_.messages()[0].channel, "EDGETRACK_TRUTH");
  EXPECT_EQ(bus_.messages()[1].channel, "EDGETRACK_POSE");
  const lcmt_pose p = poses().at(0);
  EXPECT_EQ(p.sequence, 0);
  EXPECT_EQ(p.camera_id, 3);
  EXPECT_EQ(p.target_id, 5);
  EXPECT_EQ(p.target_kind, lcmt_pose::KIND_CHECKERBOARD);
  EXPECT_DOUBLE_EQ(p.position_m[0], 0.01);
  EXPECT_DOUBLE_EQ(p.position_m[1], -0.02);
  EXPECT_DOUBLE_EQ(p.position_m[2], 0.3);
  EXPECT_NEAR(p.orientation_wxyz[0], std::cos(0.1), 1e-12);
  EXPECT_NEAR(p.orientation_wxyz[1], std::sin(0.1), 1e-12);
  EXPECT_EQ(p.corner_count, 54);
  EXPECT_TRUE(p.flags & lcmt_pose::FLAG_FOUND);
  EXPECT_FALSE(p.covariance_valid);
  EXPECT_GE(p.publish_utime, p.available_utime);
  EXPECT_GT(p.publish_wall_utime, 0);
  lcmt_truth t;
  ASSERT_GE(
      t.decode(bus_.messages()[0].data.data(), 0, static_cast<int>(bus_.messages()[0].data.size())),
      0);
  EXPECT_EQ(t.sequence, 0);
  EXPECT_EQ(t.target_id, 5);
  EXPECT_DOUBLE_EQ(t.position_m[2], 0.3);
}

TEST_F(PipelineTest, ClockOffsetMovesEveryPublishedStampButNotTheLatency) {
  PipelineOptions options;
  options.clockOffsetUs = 50'000;
  build(1, kWidth, true, options);
  const int64_t before = monotonicUtime();
  ASSERT_EQ(dut_->step(0), 0);
  dut_->publishStatusIfDue(monotonicUtime(), true);
  const lcmt_pose p = poses().at(0);
  EXPECT_GE(p.publish_utime, before + 50'000);
  EXPECT_GE(p.publish_utime, p.available_utime);
  lcmt_truth t;
  const auto& m = bus_.messages()[0];
  ASSERT_GE(t.decode(m.data.data(), 0, static_cast<int>(m.data.size())), 0);
  EXPECT_EQ(t.exposure_utime, p.exposure_utime);
  const lcmt_status s = lastStatus();
  EXPECT_GE(s.utime, p.publish_utime);
  EXPECT_LT(s.latency_max_us, 50'000);  // measured on the daemon's own clock
}

TEST_F(PipelineTest, WorldTruthIsTheTruthMovedByTheCameraPose) {
  PipelineOptions options;
  Pose worldFromCamera;
  worldFromCamera.positionM = Eigen::Vector3d(1, -0.5, 2);
  worldFromCamera.orientation =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitX()));
  options.worldFromCamera = worldFromCamera;
  build(1, kWidth, true, options);
  ASSERT_EQ(dut_->step(0), 0);
  ASSERT_EQ(bus_.messages().size(), 3u);
  EXPECT_EQ(bus_.messages()[0].channel, "EDGETRACK_TRUTH");
  EXPECT_EQ(bus_.messages()[1].channel, "EDGETRACK_WORLD_TRUTH");
  EXPECT_EQ(bus_.messages()[2].channel, "EDGETRACK_POSE");
  lcmt_truth t;
  const auto& m = bus_.messages()[1];
  ASSERT_GE(t.decode(m.data.data(), 0, static_cast<int>(m.data.size())), 0);
  // The camera-frame truth (0, 0, 0.3) turned 90 degrees about x is (0, -0.3, 0), then moved.
  EXPECT_NEAR(t.position_m[0], 1.0, 1e-12);
  EXPECT_NEAR(t.position_m[1], -0.8, 1e-12);
  EXPECT_NEAR(t.position_m[2], 2.0, 1e-12);
  EXPECT_NEAR(t.orientation_wxyz[0], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(t.orientation_wxyz[1], std::sqrt(0.5), 1e-12);
}

TEST_F(PipelineTest, NoTruthChannelTrafficForRealCameras) {
  build(1, kWidth, false);
  ASSERT_EQ(dut_->step(0), 0);
  ASSERT_EQ(bus_.messages().size(), 1u);
  EXPECT_EQ(bus_.messages()[0].channel, "EDGETRACK_POSE");
}

TEST_F(PipelineTest, TargetNotFoundPublishesNoPose) {
  build(1);
  target_->answer.found = false;
  ASSERT_EQ(dut_->step(0), 0);
  EXPECT_TRUE(poses().empty());
}

TEST_F(PipelineTest, NeverPublishesANonFinitePose) {
  build(1);
  target_->answer.pose.positionM.x() = std::numeric_limits<double>::quiet_NaN();
  ASSERT_EQ(dut_->step(0), 0);
  EXPECT_TRUE(poses().empty());
}

TEST_F(PipelineTest, NeverPublishesAPoseBehindTheCamera) {
  build(1);
  target_->answer.pose.positionM.z() = -0.3;
  ASSERT_EQ(dut_->step(0), 0);
  EXPECT_TRUE(poses().empty());
}

TEST_F(PipelineTest, NeverPublishesANonUnitQuaternion) {
  build(1);
  target_->answer.pose.orientation = Eigen::Quaterniond(2, 0, 0, 0);
  ASSERT_EQ(dut_->step(0), 0);
  EXPECT_TRUE(poses().empty());
}

TEST_F(PipelineTest, WithholdsPosesAboveTheReprojectionLimit) {
  build(1);
  target_->answer.reprojectionErrorPx = 1.5;
  ASSERT_EQ(dut_->step(0), 0);
  EXPECT_TRUE(poses().empty());
}

TEST_F(PipelineTest, QuaternionOnTheWireHasNonNegativeW) {
  build(1);
  const Eigen::Quaterniond q = target_->answer.pose.orientation;
  target_->answer.pose.orientation = Eigen::Quaterniond(-q.w(), -q.x(), -q.y(), -q.z());
  ASSERT_EQ(dut_->step(0), 0);
  const lcmt_pose p = poses().at(0);
  EXPECT_GT(p.orientation_wxyz[0], 0);
  EXPECT_NEAR(p.orientation_wxyz[1], std::sin(0.1), 1e-12);
}

TEST_F(PipelineTest, CalibrationMismatchPublishesNoPoseAndSaysSo) {
  build(1, kWidth * 2);
  ASSERT_EQ(dut_->step(0), 0);
  EXPECT_TRUE(poses().empty());
  dut_->publishStatusIfDue(0, true);
  EXPECT_EQ(lastStatus().state, lcmt_status::STATE_CALIBRATION_MISMATCH);
}

// A source whose one frame is a corrupt view: its last row is short.
class CorruptViewSource final : public FrameSource {
 public:
  int start() override { return 0; }
  void stop() override {}
  int dequeue(FrameView& f, int) override {
    if (given_) return -EPIPE;
    given_ = true;
    f = FrameView{};
    f.data = pixels_.data();
    f.width = kWidth;
    f.height = kHeight;
    f.strideBytes = kWidth;
    f.sizeBytes = pixels_.size() - 1;
    return 0;
  }
  void requeue(const FrameView&) override {}
  SourceInfo info() const override { return {}; }
  SourceCounters counters() const override { return {}; }
  const char* describe() const override { return "corrupt"; }

 private:
  std::vector<uint8_t> pixels_ = std::vector<uint8_t>(kWidth * kHeight, 128);
  bool given_ = false;
};

TEST_F(PipelineTest, CorruptViewIsCountedNotTakenForACalibrationMismatch) {
  build(1);
  CorruptViewSource corrupt;
  PipelineOptions options;
  options.cameraId = 3;  // the publisher's
  Pipeline pipeline(corrupt, *tracker_, *publisher_, options);
  ASSERT_EQ(pipeline.step(0), 0);
  EXPECT_TRUE(poses().empty());
  pipeline.publishStatusIfDue(0, true);
  const lcmt_status s = lastStatus();
  EXPECT_NE(s.state, lcmt_status::STATE_CALIBRATION_MISMATCH);
  EXPECT_EQ(s.frames_errored, 1);
}

TEST_F(PipelineTest, StatusCountsFramesPosesAndFoundRate) {
  build(4);
  for (int i = 0; i < 4; ++i) {
    target_->answer.found = i % 2 == 0;
    ASSERT_EQ(dut_->step(0), 0);
  }
  dut_->publishStatusIfDue(0, true);
  const lcmt_status s = lastStatus();
  EXPECT_EQ(s.state, lcmt_status::STATE_RUNNING);
  EXPECT_EQ(s.camera_id, 3);
  EXPECT_EQ(s.frames_received, 4);
  EXPECT_EQ(s.poses_published, 2);
  EXPECT_EQ(s.latency_count, 2);
  EXPECT_GE(s.latency_max_us, s.latency_p50_us);
  EXPECT_EQ(s.num_targets, 1);
  EXPECT_EQ(s.target_id[0], 5);
  EXPECT_DOUBLE_EQ(s.target_found_rate[0], 0.5);
}

TEST_F(PipelineTest, StatusWaitsForItsPeriod) {
  build(1);
  bus_.clear();
  dut_->publishStatusIfDue(0);
  EXPECT_EQ(bus_.messages().size(), 0u);
}

TEST_F(PipelineTest, EndOfStreamIsReported) {
  build(1);
  ASSERT_EQ(dut_->step(0), 0);
  EXPECT_EQ(dut_->step(0), -EPIPE);
}

TEST_F(PipelineTest, FailedPublishIsNotCounted) {
  build(1);
  bus_.setFailure(-ENOBUFS);
  ASSERT_EQ(dut_->step(0), 0);
  EXPECT_EQ(dut_->posesPublished(), 0u);
}

int64_t frozenNowUs() { return 5000000; }

// The status says what full tag detection costs and how often the CPU budget refused it, from the
// detectors the pipeline is given: one detection on a blank frame spends a budget of a millionth
// of a core on a clock that stands still, and the frames after it are refused.
TEST(PipelineDetectionStatusTest, StatusReportsDetectionCostAndSkips) {
  MemorySource::Config sc;
  for (int i = 0; i < 4; ++i) {
    MemorySource::Image im;
    im.width = kWidth;
    im.height = kHeight;
    im.strideBytes = kWidth;
    im.pixels.assign(static_cast<std::size_t>(kWidth) * kHeight, 128);
    sc.images.push_back(std::move(im));
  }
  std::string error;
  auto source = MemorySource::create(std::move(sc), &error);
  ASSERT_NE(source, nullptr) << error;
  ASSERT_EQ(source->start(), 0);
  AprilTagOptions o;
  o.background = true;
  o.maxCpuShare = 1e-6;  // a bucket of a quarter of a microsecond
  std::vector<std::shared_ptr<AprilTagDetector>> detectors{AprilTagDetector::create(o, &error)};
  ASSERT_NE(detectors[0], nullptr) << error;
  detectors[0]->impl().nowUs = &frozenNowUs;
  std::vector<std::unique_ptr<TargetTracker>> targets;
  targets.push_back(makeAprilTagTracker(7, detectors[0], 7, 0.05, &error));
  auto tracker = Tracker::create(CameraModel::fromVerticalFov(kWidth, kHeight, 60),
                                 std::move(targets), &error);
  ASSERT_NE(tracker, nullptr) << error;
  RecordingBus bus;
  Publisher publisher(bus, PublisherChannels{}, 3);
  PipelineOptions options;
  options.cameraId = 3;
  Pipeline dut(*source, *tracker, publisher, options);
  dut.setTagDetectors(&detectors);
  ASSERT_EQ(dut.step(0), 0);  // queues the detection
  detectors[0]->impl().search->wait();
  for (int f = 0; f < 3; ++f) ASSERT_EQ(dut.step(0), 0);  // collects it, then refused
  dut.publishStatusIfDue(monotonicUtime(), true);
  lcmt_status s{};
  for (const auto& m : bus.messages()) {
    if (m.channel == "EDGETRACK_STATUS")
      s.decode(m.data.data(), 0, static_cast<int>(m.data.size()));
  }
  EXPECT_EQ(s.detections_run, 1);
  EXPECT_EQ(s.detections_skipped, 3);
  EXPECT_GT(s.detection_cpu_share, 0.0);
}

}  // namespace
}  // namespace edgetrack
