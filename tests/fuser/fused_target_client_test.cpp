// SPDX-License-Identifier: Apache-2.0
// Tests of fuser/client/fused_target_client.h: prediction of a known constant-velocity motion,
// what is refused, and readers racing a writer thread.
#include "fuser/client/fused_target_client.h"

#include <atomic>
#include <cerrno>
#include <cmath>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "common/alloc_counter.h"
#include "edgetrack/lcmt_fused_target.hpp"
#include "fusion/pose_filter.h"

namespace edgetrack {
namespace {

constexpr int64_t kT0 = 90'000'000'000;

// A tracking state at kT0 moving at constant velocity, with a diagonal covariance.
lcmt_fused_target stateMessage(int32_t target = 7, int64_t utime = kT0) {
  lcmt_fused_target m{};
  m.target_id = target;
  m.state = lcmt_fused_target::STATE_TRACKING;
  m.utime = utime;
  m.publish_utime = utime + 2000;
  m.measurement_utime = utime;
  m.position_m[0] = 0.1;
  m.position_m[1] = -0.2;
  m.position_m[2] = 0.8;
  m.velocity_mps[0] = 0.5;
  m.velocity_mps[1] = 0.25;
  m.velocity_mps[2] = -0.125;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  m.orientation_wxyz[0] = q.w();
  m.orientation_wxyz[1] = q.x();
  m.orientation_wxyz[2] = q.y();
  m.orientation_wxyz[3] = q.z();
  m.angular_velocity_radps[2] = 1.5;
  for (int i = 0; i < 12; ++i) m.covariance[i * 13] = 1e-6 * (1 + i);
  for (int i = 0; i < 6; ++i) m.pose_covariance[i * 7] = 1e-6;
  m.acceleration_noise = 2.0;
  m.angular_acceleration_noise = 10.0;
  m.acquire_measurements = 3;
  m.coast_after_us = 150'000;
  m.lost_after_us = 1'000'000;
  m.last_accepted_utime = utime;
  m.accepted_count = 40;
  m.num_cameras = 1;
  m.camera_ids[0] = 2;
  return m;
}

std::vector<uint8_t> encoded(const lcmt_fused_target& m) {
  std::vector<uint8_t> out(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(out.data(), 0, static_cast<int>(out.size()));
  return out;
}

int feed(FusedTargetClient& dut, const lcmt_fused_target& m) {
  const auto bytes = encoded(m);
  return dut.handleMessage(bytes.data(), bytes.size());
}

TEST(FusedTargetClientTest, UnknownTargetHasNoPrediction) {
  FusedTargetClient dut;
  FusedPrediction p;
  EXPECT_FALSE(dut.predict(7, kT0, &p));
  ASSERT_EQ(feed(dut, stateMessage(7)), 0);
  EXPECT_TRUE(dut.predict(7, kT0, &p));
  EXPECT_FALSE(dut.predict(8, kT0, &p));
}

TEST(FusedTargetClientTest, PredictsTheConstantVelocityMotion) {
  FusedTargetClient dut;
  const lcmt_fused_target m = stateMessage();
  ASSERT_EQ(feed(dut, m), 0);
  const double dt = 0.05;
  FusedPrediction p;
  ASSERT_TRUE(dut.predict(7, kT0 + 50'000, &p));
  EXPECT_EQ(p.targetId, 7);
  EXPECT_EQ(p.utime, kT0 + 50'000);
  EXPECT_EQ(p.stateUtime, kT0);
  EXPECT_EQ(p.state, lcmt_fused_target::STATE_TRACKING);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(p.positionM[i], m.position_m[i] + m.velocity_mps[i] * dt, 1e-12) << i;
    EXPECT_EQ(p.velocityMps[i], m.velocity_mps[i]);
  }
  // 1.5 rad/s about the world z for 50 ms, on the left.
  const Eigen::Quaterniond q0(m.orientation_wxyz[0], m.orientation_wxyz[1], m.orientation_wxyz[2],
                              m.orientation_wxyz[3]);
  const Eigen::Quaterniond expected =
      Eigen::Quaterniond(Eigen::AngleAxisd(1.5 * dt, Eigen::Vector3d::UnitZ())) * q0;
  const Eigen::Quaterniond got(p.orientationWxyz[0], p.orientationWxyz[1], p.orientationWxyz[2],
                               p.orientationWxyz[3]);
  EXPECT_LT(got.angularDistance(expected), 1e-12);
  // Position variance: p + dt^2 v + q dt^3 / 3 (the covariance is diagonal); rotation: theta
  // carried through the rotation of the interval (about z, mixing rx and ry), + dt^2 omega +
  // q_w dt^3 / 3.
  EXPECT_NEAR(p.covariance[0], 1e-6 + dt * dt * 4e-6 + 2.0 * dt * dt * dt / 3, 1e-15);
  const double c = std::cos(1.5 * dt), sn = std::sin(1.5 * dt);
  EXPECT_NEAR(p.covariance[21],
              7e-6 * c * c + 8e-6 * sn * sn + dt * dt * 10e-6 + 10.0 * dt * dt * dt / 3, 1e-15);
  // ... what the fuser's own filter predicts from the same state.
  FilterState s;
  s.started = true;
  s.timeUtime = kT0;
  s.positionM = Eigen::Vector3d(m.position_m[0], m.position_m[1], m.position_m[2]);
  s.velocityMps = Eigen::Vector3d(m.velocity_mps[0], m.velocity_mps[1], m.velocity_mps[2]);
  s.orientation = q0;
  s.angularVelocityRadps = Eigen::Vector3d(0, 0, 1.5);
  for (int i = 0; i < 12; ++i) s.covariance(i, i) = m.covariance[i * 13];
  s.lastAcceptedUtime = kT0;
  s.acceptedCount = 40;
  PoseFilterOptions o;
  o.accelerationNoise = 2.0;
  const PosePrediction r = predictFromState(s, o, kT0 + 50'000);
  for (int i = 0; i < 36; ++i) EXPECT_DOUBLE_EQ(p.covariance[i], r.covariance(i / 6, i % 6)) << i;
}

TEST(FusedTargetClientTest, TheLifecycleFollowsTheTimeAskedFor) {
  FusedTargetClient dut;
  ASSERT_EQ(feed(dut, stateMessage()), 0);
  FusedPrediction p;
  ASSERT_TRUE(dut.predict(7, kT0 + 150'000, &p));
  EXPECT_EQ(p.state, lcmt_fused_target::STATE_TRACKING);
  ASSERT_TRUE(dut.predict(7, kT0 + 150'001, &p));
  EXPECT_EQ(p.state, lcmt_fused_target::STATE_COASTING);
  ASSERT_TRUE(dut.predict(7, kT0 + 1'000'001, &p));
  EXPECT_EQ(p.state, lcmt_fused_target::STATE_LOST);
}

TEST(FusedTargetClientTest, RefusesWhatItCannotPredictFrom) {
  FusedTargetClient dut;
  const uint8_t junk[16] = {};
  EXPECT_EQ(dut.handleMessage(junk, sizeof(junk)), -EMSGSIZE);
  lcmt_fused_target predicted = stateMessage();
  predicted.flags = lcmt_fused_target::FLAG_PREDICTED;
  EXPECT_EQ(feed(dut, predicted), -EINVAL);
  lcmt_fused_target broken = stateMessage();
  broken.orientation_wxyz[0] = 3;
  EXPECT_EQ(feed(dut, broken), -EDOM);
  EXPECT_EQ(dut.messagesRefused(), 3);
  EXPECT_EQ(dut.messagesStored(), 0);
  for (int id = 0; id < FusedTargetClient::kMaxTargets; ++id) {
    ASSERT_EQ(feed(dut, stateMessage(id)), 0);
  }
  EXPECT_EQ(feed(dut, stateMessage(1000)), -ENOSPC);
  EXPECT_EQ(feed(dut, stateMessage(5, kT0 + 10)), 0);  // a held target still updates
}

TEST(FusedTargetClientTest, AnOlderStateDoesNotReplaceANewerOne) {
  FusedTargetClient dut;
  ASSERT_EQ(feed(dut, stateMessage(7, kT0 + 1000)), 0);
  lcmt_fused_target older = stateMessage(7, kT0);
  older.position_m[0] = 5;
  EXPECT_EQ(feed(dut, older), 0);
  FusedPrediction p;
  ASSERT_TRUE(dut.predict(7, kT0 + 1000, &p));
  EXPECT_EQ(p.stateUtime, kT0 + 1000);
  EXPECT_NEAR(p.positionM[0], 0.1, 1e-12);
}

TEST(FusedTargetClientTest, NeitherFeedingNorPredictingAllocates) {
  FusedTargetClient dut;
  std::vector<std::vector<uint8_t>> messages;
  for (int k = 0; k < 100; ++k) messages.push_back(encoded(stateMessage(k % 4, kT0 + k)));
  FusedPrediction p;
  AllocationCounter::start();
  for (const auto& m : messages) ASSERT_EQ(dut.handleMessage(m.data(), m.size()), 0);
  for (int k = 0; k < 1000; ++k) ASSERT_TRUE(dut.predict(k % 4, kT0 + 1000 + k, &p));
  EXPECT_EQ(AllocationCounter::stop(), 0);
}

// A writer thread stores states whose fields are tied together (position (k, 2k, 3k), its time
// kT0 + k, its covariance k-dependent); readers predicting at the state's own time must always
// see one whole state, never a mix of two.
TEST(FusedTargetClientTest, ReadersRacingTheWriterNeverSeeATornState) {
  FusedTargetClient dut;
  constexpr int kStates = 20000;
  std::vector<std::vector<uint8_t>> messages;
  messages.reserve(kStates);
  for (int k = 1; k <= kStates; ++k) {
    lcmt_fused_target m = stateMessage(3, kT0 + k);
    m.position_m[0] = k;
    m.position_m[1] = 2.0 * k;
    m.position_m[2] = 3.0 * k;
    for (int i = 0; i < 3; ++i) m.velocity_mps[i] = 0;
    for (int i = 0; i < 12; ++i) m.covariance[i * 13] = 1e-6 * k;
    m.last_accepted_utime = m.utime;
    messages.push_back(encoded(m));
  }
  ASSERT_EQ(dut.handleMessage(messages[0].data(), messages[0].size()), 0);
  std::atomic<bool> done{false};
  std::atomic<long> torn{0};
  std::atomic<long> reads{0};
  std::vector<std::thread> readers;
  for (int r = 0; r < 2; ++r) {
    readers.emplace_back([&] {
      FusedPrediction p;
      int64_t lastTime = 0;
      while (!done.load(std::memory_order_relaxed)) {
        // Predicting at the far past keeps the velocity-free position and shows the state's time.
        if (!dut.predict(3, kT0, &p)) continue;
        const double k = p.positionM[0];
        const bool whole = p.positionM[1] == 2 * k && p.positionM[2] == 3 * k &&
                           p.stateUtime == kT0 + static_cast<int64_t>(k) &&
                           p.stateUtime >= lastTime;
        torn.fetch_add(whole ? 0 : 1, std::memory_order_relaxed);
        lastTime = p.stateUtime;
        reads.fetch_add(1, std::memory_order_relaxed);
      }
    });
  }
  for (int pass = 0; pass < 5; ++pass) {
    for (const auto& m : messages) dut.handleMessage(m.data(), m.size());
  }
  done = true;
  for (auto& t : readers) t.join();
  EXPECT_EQ(torn.load(), 0) << "of " << reads.load() << " reads";
  EXPECT_GT(reads.load(), 0);
  // The first message, the first pass, and each later pass's last message (as new as the state
  // held: a lifecycle change is stored); the rest of the later passes are older, and dropped.
  EXPECT_EQ(dut.messagesStored(), 1 + kStates + 4);
}

}  // namespace
}  // namespace edgetrack
