// SPDX-License-Identifier: Apache-2.0
// Tests of fuser/fusion_core.h: routing, clocks, world mapping, dead cameras, lifecycle, status,
// driven message by message on a made-up master clock through a recording bus.
#include "fuser/fusion_core.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "common/alloc_counter.h"
#include "transport/decode.h"
#include "transport/recording_bus.h"

namespace edgetrack {
namespace {

constexpr int64_t kMasterStart = 50'000'000'000;   // master clock at the first message
constexpr int64_t kHostOffsetUs = -3'600'000'000;  // host clock = master clock + this
constexpr int64_t kDelayUs = 800;                  // network delay, every message
constexpr int64_t kPublishAfterExposureUs = 6'000;
constexpr int64_t kFramePeriodUs = 33'333;

Extrinsics extrinsicsOf(int32_t id, const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
  Extrinsics e;
  e.cameraId = id;
  e.worldFromCamera.positionM = t;
  e.worldFromCamera.orientation = q;
  return e;
}

FuserCameraConfig cameraConfig(int32_t id, const char* poseChannel, const char* statusChannel,
                               const Extrinsics& e) {
  FuserCameraConfig c;
  c.cameraId = id;
  c.poseChannel = poseChannel;
  c.statusChannel = statusChannel;
  c.extrinsics = e;
  return c;
}

// Cameras 1 and 2 share the default channels; camera 3 has its own. Camera 2 sits at (1, 2, 3),
// turned 90 degrees about the world z axis.
FuserConfig testConfig() {
  FuserConfig c;
  c.cameraTimeoutS = 0.3;
  c.statusPeriodS = 1.0;
  c.clock.minSamples = 4;
  c.clock.mergeSpacingUs = 0;
  c.clock.stepConfirmSamples = 4;
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  c.cameras.push_back(
      cameraConfig(1, "EDGETRACK_POSE", "EDGETRACK_STATUS",
                   extrinsicsOf(1, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity())));
  c.cameras.push_back(cameraConfig(2, "EDGETRACK_POSE", "EDGETRACK_STATUS",
                                   extrinsicsOf(2, Eigen::Vector3d(1, 2, 3), turn)));
  c.cameras.push_back(
      cameraConfig(3, "CAM3_POSE", "CAM3_STATUS",
                   extrinsicsOf(3, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity())));
  return c;
}

// A found pose of `target` at `positionCamera` (orientation in the camera frame), exposed at master
// time `exposureMaster`, as camera `camera`'s host stamps it.
lcmt_pose poseMessage(int32_t camera, int32_t target, int64_t exposureMaster,
                      const Eigen::Vector3d& positionCamera, int64_t hostOffsetUs = kHostOffsetUs,
                      const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity()) {
  lcmt_pose m{};
  m.sequence = exposureMaster / kFramePeriodUs;
  m.exposure_utime = exposureMaster + hostOffsetUs;
  m.available_utime = m.exposure_utime + 1000;
  m.publish_utime = m.exposure_utime + kPublishAfterExposureUs;
  m.publish_wall_utime = 1'700'000'000'000'000 + m.publish_utime;
  m.camera_id = camera;
  m.target_id = target;
  m.target_kind = lcmt_pose::KIND_CHECKERBOARD;
  for (int i = 0; i < 3; ++i) m.position_m[i] = positionCamera[i];
  m.orientation_wxyz[0] = orientation.w();
  m.orientation_wxyz[1] = orientation.x();
  m.orientation_wxyz[2] = orientation.y();
  m.orientation_wxyz[3] = orientation.z();
  m.covariance_valid = 1;
  for (int i = 0; i < 6; ++i) m.covariance[i * 7] = 1e-6;
  m.corner_count = 54;
  m.flags = lcmt_pose::FLAG_FOUND;
  return m;
}

lcmt_status statusMessage(int32_t camera, int64_t master, int64_t hostOffsetUs = kHostOffsetUs) {
  lcmt_status m{};
  m.utime = master + hostOffsetUs;
  m.wall_utime = 1'700'000'000'000'000 + m.utime;
  m.camera_id = camera;
  m.state = lcmt_status::STATE_RUNNING;
  m.interval_us = 100'000;
  return m;
}

template <typename Message>
std::vector<uint8_t> encoded(const Message& m) {
  std::vector<uint8_t> out(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(out.data(), 0, static_cast<int>(out.size()));
  return out;
}

class FusionCoreTest : public ::testing::Test {
 protected:
  void make(const FuserConfig& config) { dut_ = std::make_unique<FusionCore>(config, bus_); }

  // Delivers `m` on `channel` when the host's publish stamp reaches the master, kDelayUs later.
  void deliver(const char* channel, const lcmt_pose& m, int64_t hostOffsetUs = kHostOffsetUs) {
    const auto bytes = encoded(m);
    dut_->onMessage(channel, bytes.data(), bytes.size(), m.publish_utime - hostOffsetUs + kDelayUs);
  }
  void deliver(const char* channel, const lcmt_status& m, int64_t hostOffsetUs = kHostOffsetUs) {
    const auto bytes = encoded(m);
    dut_->onMessage(channel, bytes.data(), bytes.size(), m.utime - hostOffsetUs + kDelayUs);
  }
  // Frames k = 0 .. n-1 of camera 1 seeing target 7 at rest at (0.1, 0.2, 1.0).
  void feedCamera1(int n, int64_t start = kMasterStart) {
    for (int k = 0; k < n; ++k) {
      deliver("EDGETRACK_POSE", poseMessage(1, 7, start + k * kFramePeriodUs, {0.1, 0.2, 1.0}));
    }
  }

  template <typename Message>
  std::vector<Message> published(const char* channel) const {
    std::vector<Message> out;
    for (const auto& m : bus_.messages()) {
      if (m.channel != channel) continue;
      Message msg{};
      EXPECT_EQ(decode(m.data.data(), m.data.size(), &msg), 0) << channel;
      out.push_back(msg);
    }
    return out;
  }
  std::vector<lcmt_fused_target> fused() const {
    return published<lcmt_fused_target>("EDGETRACK_FUSED");
  }
  std::vector<lcmt_fusion_status> statuses() const {
    return published<lcmt_fusion_status>("EDGETRACK_FUSION_STATUS");
  }

  RecordingBus bus_;
  std::unique_ptr<FusionCore> dut_;
};

TEST_F(FusionCoreTest, SubscribesToEachInputChannelOnce) {
  make(testConfig());
  EXPECT_EQ(dut_->inputChannels(), (std::vector<std::string>{"EDGETRACK_POSE", "EDGETRACK_STATUS",
                                                             "CAM3_POSE", "CAM3_STATUS"}));
}

TEST_F(FusionCoreTest, RoutesMessagesByChannelAndCameraId) {
  make(testConfig());
  feedCamera1(6);
  for (int k = 0; k < 5; ++k) {
    deliver("EDGETRACK_POSE", poseMessage(2, 7, kMasterStart + k * kFramePeriodUs, {0, 0, 1}));
    deliver("CAM3_POSE", poseMessage(3, 8, kMasterStart + k * kFramePeriodUs, {0, 0, 1}));
  }
  deliver("EDGETRACK_STATUS", statusMessage(2, kMasterStart));
  EXPECT_EQ(dut_->cameraCounters(0).poses, 6);
  EXPECT_EQ(dut_->cameraCounters(1).poses, 5);
  EXPECT_EQ(dut_->cameraCounters(1).statuses, 1);
  EXPECT_EQ(dut_->cameraCounters(2).poses, 5);
  // Camera 3 on the shared channel, camera 9 anywhere: not configured there.
  deliver("EDGETRACK_POSE", poseMessage(3, 8, kMasterStart, {0, 0, 1}));
  deliver("CAM3_POSE", poseMessage(9, 8, kMasterStart, {0, 0, 1}));
  EXPECT_EQ(dut_->unknownCameraCount(), 2);
  EXPECT_EQ(dut_->cameraCounters(2).poses, 5);
  // A channel nobody configured is ignored; a status on a pose channel and garbage are malformed.
  deliver("OTHER_POSE", poseMessage(1, 7, kMasterStart, {0, 0, 1}));
  deliver("EDGETRACK_POSE", statusMessage(1, kMasterStart));
  const uint8_t junk[5] = {1, 2, 3, 4, 5};
  dut_->onMessage("CAM3_STATUS", junk, sizeof(junk), kMasterStart);
  EXPECT_EQ(dut_->malformedCount(), 2);
  EXPECT_EQ(dut_->cameraCounters(0).poses, 6);
  ASSERT_NE(dut_->targetFilter(7), nullptr);
  ASSERT_NE(dut_->targetFilter(8), nullptr);
  EXPECT_EQ(dut_->targetFilter(9), nullptr);
}

TEST_F(FusionCoreTest, PosesWaitForTheCameraClockThenGoInOnTheMasterClock) {
  make(testConfig());
  feedCamera1(10);
  // min_samples 4: the first three are dropped, counted.
  EXPECT_EQ(dut_->cameraCounters(0).noClock, 3);
  EXPECT_EQ(dut_->cameraCounters(0).accepted, 7);
  const auto out = fused();
  ASSERT_EQ(out.size(), 7u);
  EXPECT_TRUE(out[0].flags & lcmt_fused_target::FLAG_NEW_TRACK);
  // The estimate includes the path's delay (one-way stamps cannot see it): exposure + delay.
  const int64_t exposure = kMasterStart + 9 * kFramePeriodUs;
  EXPECT_EQ(out.back().utime, exposure + kDelayUs);
  EXPECT_EQ(out.back().measurement_utime, exposure + kDelayUs);
  EXPECT_EQ(out.back().measurement_camera_id, 1);
  EXPECT_EQ(out.back().state, lcmt_fused_target::STATE_TRACKING);
  EXPECT_EQ(out.back().sequence, 6);
  EXPECT_EQ(out.back().num_cameras, 1);
  EXPECT_EQ(out.back().camera_ids[0], 1);
  EXPECT_NEAR(out.back().position_m[0], 0.1, 1e-9);
  EXPECT_NEAR(out.back().position_m[2], 1.0, 1e-9);
  // The model travels with the state.
  EXPECT_EQ(out.back().coast_after_us, PoseFilterOptions{}.coastAfterUs);
  EXPECT_EQ(out.back().acceleration_noise, PoseFilterOptions{}.accelerationNoise);
}

TEST_F(FusionCoreTest, PosesAreMappedIntoTheWorldWithTheirCamerasExtrinsics) {
  make(testConfig());
  // Camera 2 at (1, 2, 3), turned 90 degrees about z: camera (0.5, 0, 2) is world (1, 2.5, 5).
  for (int k = 0; k < 8; ++k) {
    deliver("EDGETRACK_POSE", poseMessage(2, 5, kMasterStart + k * kFramePeriodUs, {0.5, 0, 2}));
  }
  const auto out = fused();
  ASSERT_FALSE(out.empty());
  const lcmt_fused_target& f = out.back();
  EXPECT_NEAR(f.position_m[0], 1.0, 1e-9);
  EXPECT_NEAR(f.position_m[1], 2.5, 1e-9);
  EXPECT_NEAR(f.position_m[2], 5.0, 1e-9);
  // The target's orientation in the world is the camera's.
  EXPECT_NEAR(f.orientation_wxyz[0], std::cos(M_PI / 4), 1e-9);
  EXPECT_NEAR(f.orientation_wxyz[3], std::sin(M_PI / 4), 1e-9);
  // The camera's depth axis (its z) is the world's z here: the depth variance 1e-6 plus the floor
  // lies on the world z diagonal of the pose covariance, and the world x variance is camera y's.
  EXPECT_GT(f.pose_covariance[14], 0);
  EXPECT_EQ(f.pose_covariance[2 * 6 + 2], f.covariance[2 * 12 + 2]);
  EXPECT_EQ(f.pose_covariance[3 * 6 + 3], f.covariance[6 * 12 + 6]);
}

TEST_F(FusionCoreTest, TwoCamerasContributeToOneTarget) {
  make(testConfig());
  // The same world point (0.1, 0.2, 1.0) seen by camera 1 (identity) and camera 2.
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d inCamera2 =
      turn.inverse() * (Eigen::Vector3d(0.1, 0.2, 1.0) - Eigen::Vector3d(1, 2, 3));
  for (int k = 0; k < 10; ++k) {
    const int64_t t = kMasterStart + k * kFramePeriodUs;
    deliver("EDGETRACK_POSE", poseMessage(1, 7, t, {0.1, 0.2, 1.0}));
    deliver("EDGETRACK_POSE",
            poseMessage(2, 7, t + kFramePeriodUs / 2, inCamera2, kHostOffsetUs, turn.inverse()));
  }
  EXPECT_EQ(dut_->cameraCounters(0).rejected + dut_->cameraCounters(1).rejected, 0);
  const auto out = fused();
  ASSERT_FALSE(out.empty());
  EXPECT_EQ(out.back().num_cameras, 2);
  EXPECT_NEAR(out.back().position_m[1], 0.2, 1e-6);
  dut_->tick(out.back().publish_utime, 0);
  const auto s = statuses();
  ASSERT_EQ(s.size(), 1u);
  ASSERT_EQ(s[0].num_targets, 1);
  EXPECT_EQ(s[0].target_id[0], 7);
  EXPECT_EQ(s[0].target_num_cameras[0], 2);
  EXPECT_EQ(s[0].target_state[0], lcmt_fusion_status::TARGET_TRACKING);
}

TEST_F(FusionCoreTest, AnOutlierIsRejectedAndCountedAndPublishesNothing) {
  make(testConfig());
  feedCamera1(10);
  const std::size_t before = fused().size();
  deliver("EDGETRACK_POSE", poseMessage(1, 7, kMasterStart + 10 * kFramePeriodUs, {0.1, 1.2, 1}));
  EXPECT_EQ(dut_->cameraCounters(0).rejected, 1);
  EXPECT_EQ(fused().size(), before);
}

TEST_F(FusionCoreTest, ImplausibleAndBackwardsPosesAreRefusedBeforeTheFilter) {
  make(testConfig());
  feedCamera1(10);
  const std::size_t before = fused().size();
  const int64_t next = kMasterStart + 10 * kFramePeriodUs;
  deliver("EDGETRACK_POSE", poseMessage(1, 7, next, {0.1, 0.2, 1e300}));  // absurdly far
  deliver("EDGETRACK_POSE", poseMessage(1, 7, next, {0.1, 200, 1}));      // 200 m away
  EXPECT_EQ(dut_->cameraCounters(0).implausible, 2);
  const int64_t acceptedBefore = dut_->cameraCounters(0).accepted;
  // A sequence already used by camera 1 for target 7 (another publisher with its id, a replay).
  lcmt_pose again = poseMessage(1, 7, next, {0.1, 0.2, 1.0});
  again.sequence = 3;
  deliver("EDGETRACK_POSE", again);
  EXPECT_EQ(dut_->cameraCounters(0).sequenceBackwards, 1);
  EXPECT_EQ(fused().size(), before);
  EXPECT_EQ(dut_->cameraCounters(0).rejected, 0);
  // Another target of the same frame has its own sequence.
  deliver("EDGETRACK_POSE", poseMessage(1, 8, next, {0.1, 0.2, 1.0}));
  EXPECT_EQ(dut_->cameraCounters(0).sequenceBackwards, 1);
  EXPECT_EQ(dut_->cameraCounters(0).accepted, acceptedBefore + 1);
}

TEST_F(FusionCoreTest, AnOutOfSequencePoseIsPlacedAndFlagged) {
  make(testConfig());
  feedCamera1(10);
  // Camera 3 (own clock, same offset) reports a frame exposed between camera 1's last two.
  for (int k = 0; k < 4; ++k) deliver("CAM3_STATUS", statusMessage(3, kMasterStart + k * 100'000));
  deliver("CAM3_POSE", poseMessage(3, 7, kMasterStart + 8 * kFramePeriodUs + 1000, {0.1, 0.2, 1}));
  EXPECT_EQ(dut_->cameraCounters(2).outOfSequence, 1);
  EXPECT_EQ(dut_->cameraCounters(2).accepted, 1);
  const auto out = fused();
  EXPECT_TRUE(out.back().flags & lcmt_fused_target::FLAG_OUT_OF_SEQUENCE);
  EXPECT_EQ(out.back().measurement_camera_id, 3);
  EXPECT_LT(out.back().measurement_utime, out.back().utime);
}

TEST_F(FusionCoreTest, APoseWithoutCovarianceGetsTheDefaultAndIsFlagged) {
  FuserConfig c = testConfig();
  c.defaultPositionSigmaM = 0.01;
  make(c);
  for (int k = 0; k < 5; ++k) {
    lcmt_pose m = poseMessage(1, 7, kMasterStart + k * kFramePeriodUs, {0, 0, 1});
    m.covariance_valid = 0;
    std::fill(std::begin(m.covariance), std::end(m.covariance), 0.0);
    deliver("EDGETRACK_POSE", m);
  }
  const auto out = fused();
  ASSERT_FALSE(out.empty());
  EXPECT_TRUE(out[0].flags & lcmt_fused_target::FLAG_COVARIANCE_ASSIGNED);
  // The track started from it: 1 cm plus the floor, squared.
  EXPECT_NEAR(out[0].pose_covariance[0], 1e-4 + 1e-8, 1e-12);
}

TEST_F(FusionCoreTest, ACameraIsDeadAfterTheTimeoutAndTheStatusSaysSoAtOnce) {
  make(testConfig());
  dut_->tick(kMasterStart - 1000, 0);  // the first status: nobody heard yet
  feedCamera1(5);
  const int64_t last = kMasterStart + 4 * kFramePeriodUs + kPublishAfterExposureUs + kDelayUs;
  dut_->tick(last, 0);  // camera 1 alive: a status at once
  auto s = statuses();
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].alive[0], 0);
  EXPECT_EQ(s[0].since_last_message_us[0], -1);
  EXPECT_EQ(s[1].alive[0], 1);
  EXPECT_EQ(s[1].alive[1], 0);
  EXPECT_EQ(s[1].num_cameras, 3);
  EXPECT_EQ(s[1].camera_id[2], 3);
  // Until the timeout it stays alive, and nothing new is published; just past it, dead at once.
  EXPECT_LE(dut_->nextDeadlineUtime(), last + 300'000 + 1);
  dut_->tick(last + 300'000, 0);
  EXPECT_TRUE(dut_->cameraAlive(0, last + 300'000));
  EXPECT_EQ(statuses().size(), 2u);
  dut_->tick(last + 300'001, 0);
  s = statuses();
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[2].alive[0], 0);
  EXPECT_EQ(s[2].since_last_message_us[0], 300'001);
  EXPECT_EQ(s[2].utime, last + 300'001);
  // It comes back with its next message.
  deliver("EDGETRACK_STATUS", statusMessage(1, last + 400'000));
  dut_->tick(last + 400'000 + kDelayUs, 0);
  s = statuses();
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[3].alive[0], 1);
  EXPECT_EQ(s[3].camera_state[0], lcmt_status::STATE_RUNNING);
}

TEST_F(FusionCoreTest, AClockStepIsCountedAndNoPoseGoesInOnAStaleClock) {
  make(testConfig());
  feedCamera1(10);
  ASSERT_EQ(dut_->cameraCounters(0).accepted, 7);
  // Camera 1's host reboots: its monotonic clock now reads 10 s at master kMasterStart + 1 s.
  const int64_t rebootOffset = 10'000'000 - (kMasterStart + 1'000'000);
  const int64_t t0 = kMasterStart + 1'000'000;
  for (int k = 0; k < 8; ++k) {
    deliver("EDGETRACK_POSE",
            poseMessage(1, 7, t0 + k * kFramePeriodUs, {0.1, 0.2, 1.0}, rebootOffset),
            rebootOffset);
  }
  // step_confirm_samples 4: four held (dropped), the step, then the new estimate at once (four
  // slots is min_samples); the rest go in at their true master times.
  const ClockSync& clock = dut_->cameraClock(0);
  EXPECT_EQ(clock.offsetStepCount(), 1);
  EXPECT_EQ(dut_->cameraCounters(0).noClock, 3 + 3);
  const auto out = fused();
  ASSERT_FALSE(out.empty());
  EXPECT_EQ(out.back().utime, t0 + 7 * kFramePeriodUs + kDelayUs);
  EXPECT_EQ(dut_->cameraCounters(0).tooLate, 0);
  dut_->tick(out.back().publish_utime, 0);
  const auto s = statuses();
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s.back().clock_steps[0], 1);
  EXPECT_EQ(s.back().clock_valid[0], 1);
  EXPECT_NEAR(s.back().clock_offset_us[0], -rebootOffset + kDelayUs, 1);
  EXPECT_EQ(s.back().measurements_no_clock[0], 6);
}

TEST_F(FusionCoreTest, StatusCarriesCountersRatesAndLatencies) {
  make(testConfig());
  dut_->tick(kMasterStart, 0);
  feedCamera1(30);  // one second of poses, the last 27 in
  const int64_t now = kMasterStart + 1'000'000;
  dut_->tick(now, 0);
  const auto s = statuses();
  ASSERT_GE(s.size(), 2u);
  const lcmt_fusion_status& m = s.back();
  EXPECT_EQ(m.utime, now);
  EXPECT_EQ(m.interval_us, now - s[s.size() - 2].utime);
  EXPECT_EQ(m.measurements_accepted[0], 27);
  EXPECT_EQ(m.measurements_no_clock[0], 3);
  EXPECT_EQ(m.measurements_rejected[0], 0);
  EXPECT_EQ(m.latency_count[0], 27);
  // Exposure to arrival on the master clock: publish delay plus the network's, less the delay the
  // estimate took into the offset.
  EXPECT_NEAR(m.latency_mean_us[0], kPublishAfterExposureUs, 1);
  EXPECT_EQ(m.latency_max_us[0], kPublishAfterExposureUs);
  EXPECT_NEAR(m.clock_offset_us[0], -kHostOffsetUs + kDelayUs, 1);
  EXPECT_EQ(m.clock_valid[0], 1);
  EXPECT_EQ(m.clock_valid[1], 0);
  EXPECT_GT(m.pose_rate_hz[0], 0);
  EXPECT_EQ(m.num_targets, 1);
  EXPECT_EQ(m.since_last_measurement_us[0], now - (kMasterStart + 29 * kFramePeriodUs + kDelayUs));
  EXPECT_EQ(m.malformed_messages, 0);
  EXPECT_EQ(m.publish_failures, 0);
}

TEST_F(FusionCoreTest, ATargetCoastsThenIsLostWithAMessageEachTime) {
  make(testConfig());
  feedCamera1(10);
  const lcmt_fused_target last = fused().back();
  const int64_t coast = last.last_accepted_utime + last.coast_after_us + 1;
  EXPECT_LE(dut_->nextDeadlineUtime(), coast);
  dut_->tick(coast, 0);
  auto out = fused();
  ASSERT_EQ(out.back().state, lcmt_fused_target::STATE_COASTING);
  EXPECT_TRUE(out.back().flags & lcmt_fused_target::FLAG_STATE_CHANGE);
  EXPECT_TRUE(out.back().flags & lcmt_fused_target::FLAG_COASTING);
  EXPECT_EQ(out.back().measurement_camera_id, -1);
  const std::size_t n = out.size();
  dut_->tick(coast + 1000, 0);  // no change: nothing
  EXPECT_EQ(fused().size(), n);
  dut_->tick(last.last_accepted_utime + last.lost_after_us + 1, 0);
  out = fused();
  ASSERT_EQ(out.size(), n + 1);
  EXPECT_EQ(out.back().state, lcmt_fused_target::STATE_LOST);
}

TEST_F(FusionCoreTest, PredictedOutputCarriesTheStateToTheTick) {
  FuserConfig c = testConfig();
  c.predictedChannel = "EDGETRACK_PREDICTED";
  c.predictedRateHz = 1000;
  make(c);
  dut_->tick(kMasterStart, 0);
  feedCamera1(10);
  const lcmt_fused_target last = fused().back();
  const int64_t now = last.utime + 2'000;
  dut_->tick(now, 0);
  const auto predicted = published<lcmt_fused_target>("EDGETRACK_PREDICTED");
  ASSERT_FALSE(predicted.empty());
  const lcmt_fused_target& p = predicted.back();
  EXPECT_TRUE(p.flags & lcmt_fused_target::FLAG_PREDICTED);
  EXPECT_EQ(p.utime, now);
  EXPECT_EQ(p.last_accepted_utime, last.last_accepted_utime);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(p.position_m[i], last.position_m[i] + last.velocity_mps[i] * 0.002, 1e-12);
  EXPECT_GT(p.pose_covariance[0], last.pose_covariance[0]);
  // Every millisecond, at most: the next is due 1 ms after this one.
  EXPECT_LE(dut_->nextDeadlineUtime(), now + 1000);
}

TEST_F(FusionCoreTest, MoreTargetsThanItsCapacityAreCountedNotTracked) {
  make(testConfig());
  feedCamera1(4);
  for (int id = 100; id < 100 + FuserConfig::kMaxTargets; ++id) {
    deliver("EDGETRACK_POSE", poseMessage(1, id, kMasterStart + 5 * kFramePeriodUs, {0, 0, 1}));
  }
  EXPECT_EQ(dut_->targetCount(), FuserConfig::kMaxTargets);
  EXPECT_EQ(dut_->targetOverflowCount(), 1);
}

TEST_F(FusionCoreTest, PublishFailuresAreCounted) {
  make(testConfig());
  bus_.setFailure(-ENOBUFS);
  feedCamera1(6);
  dut_->tick(kMasterStart + 10 * kFramePeriodUs, 0);
  // 3 fused, 1 status (the first, with camera 1 alive), 1 coasting.
  EXPECT_EQ(dut_->publishFailureCount(), 3 + 1 + 1);
}

// A bus that keeps nothing: publish() must not allocate for the steady-state check.
class CountingBus final : public MessageBus {
 public:
  int publish(const char*, const uint8_t*, std::size_t) override {
    ++count;
    return 0;
  }
  long count = 0;
};

TEST(FusionCoreAllocationTest, SteadyStateAllocatesNothing) {
  FuserConfig c = testConfig();
  c.predictedChannel = "EDGETRACK_PREDICTED";
  CountingBus bus;
  FusionCore dut(c, bus);
  std::vector<std::vector<uint8_t>> poses;
  std::vector<int64_t> arrivals;
  for (int k = 0; k < 400; ++k) {
    // Cameras 1 and 3 (both at the world's origin) see the target at rest.
    const lcmt_pose m =
        poseMessage(1 + 2 * (k % 2), 7, kMasterStart + k * kFramePeriodUs / 2, {0.1, 0.2, 1.0});
    poses.push_back(encoded(m));
    arrivals.push_back(m.publish_utime - kHostOffsetUs + kDelayUs);
  }
  const auto channel = [](std::size_t k) { return k % 2 == 0 ? "EDGETRACK_POSE" : "CAM3_POSE"; };
  for (std::size_t k = 0; k < 100; ++k) {
    dut.onMessage(channel(k), poses[k].data(), poses[k].size(), arrivals[k]);
    dut.tick(arrivals[k], 0);
  }
  AllocationCounter::start();
  for (std::size_t k = 100; k < poses.size(); ++k) {
    dut.onMessage(channel(k), poses[k].data(), poses[k].size(), arrivals[k]);
    dut.tick(arrivals[k] + 500, 0);
  }
  dut.tick(arrivals.back() + 2'000'000, 0);  // coasting, lost, dead cameras, a status
  EXPECT_EQ(AllocationCounter::stop(), 0);
  const FuserCameraCounters& c3 = dut.cameraCounters(2);
  EXPECT_GT(c3.accepted, 100);
  EXPECT_GT(bus.count, 300);
}

}  // namespace
}  // namespace edgetrack
