// SPDX-License-Identifier: Apache-2.0
// Fully populated example messages for the transport tests, every field distinct and non-zero.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "edgetrack/lcmt_pose.hpp"
#include "edgetrack/lcmt_status.hpp"
#include "edgetrack/lcmt_truth.hpp"

namespace edgetrack::test {

inline constexpr int32_t kCameraId = 3;

inline lcmt_pose samplePose() {
  lcmt_pose m{};
  m.sequence = 123456789012LL;
  m.exposure_utime = 1000001;
  m.available_utime = 1016002;
  m.publish_utime = 1021003;
  m.publish_wall_utime = 1700000000123456LL;
  m.camera_id = kCameraId;
  m.target_id = 65535;
  m.target_kind = lcmt_pose::KIND_APRILTAG;
  m.position_m[0] = 0.125;
  m.position_m[1] = -0.0625;
  m.position_m[2] = 0.75;
  // 30 degrees about (1, 2, 2) / 3.
  const double half = M_PI / 12;
  m.orientation_wxyz[0] = std::cos(half);
  m.orientation_wxyz[1] = std::sin(half) / 3;
  m.orientation_wxyz[2] = 2 * std::sin(half) / 3;
  m.orientation_wxyz[3] = 2 * std::sin(half) / 3;
  m.covariance_valid = 1;
  for (int i = 0; i < 36; ++i) m.covariance[i] = 1e-6 * (i + 1);
  m.reprojection_error_px = 0.083;
  m.corner_count = 54;
  // lcm-gen makes each int32 constant its own enum; C++20 deprecates OR-ing two enums.
  m.flags = int32_t{lcmt_pose::FLAG_FOUND} | lcmt_pose::FLAG_REFINED | lcmt_pose::FLAG_TRACKED;
  m.processing_us = 3912.5;
  m.ambiguity = 0.25;
  m.tag_count = 2;
  m.tag_ids[0] = 3;
  m.tag_ids[1] = 586;
  return m;
}

inline lcmt_status sampleStatus() {
  lcmt_status m{};
  m.utime = 5000000;
  m.wall_utime = 1700000004000000LL;
  m.camera_id = kCameraId;
  m.state = lcmt_status::STATE_RUNNING;
  m.interval_us = 1000250;
  m.frames_received = 6000;
  m.frames_dropped = 7;
  m.frames_errored = 2;
  m.poses_published = 11990;
  m.frame_rate_hz = 59.94;
  m.pose_rate_hz = 119.5;
  m.latency_count = 60;
  m.latency_p50_us = 4100;
  m.latency_p99_us = 9800;
  m.latency_max_us = 12001;
  m.num_targets = 3;
  for (int i = 0; i < 3; ++i) {
    m.target_id[i] = 10 + i;
    m.target_found_rate[i] = 1.0 - 0.25 * i;
  }
  m.time_in_state_us = 4200000;
  m.camera_losses = 3;
  m.camera_reopens = 2;
  m.camera_open_failures = 5;
  m.camera_last_errno = 19;  // ENODEV
  m.camera_retry_in_us = 750000;
  m.detection_cpu_share = 0.125;
  m.detections_run = 314;
  m.detections_skipped = 27;
  return m;
}

inline lcmt_truth sampleTruth() {
  lcmt_truth m{};
  m.sequence = 123456789012LL;
  m.exposure_utime = 1000001;
  m.camera_id = kCameraId;
  m.target_id = 42;
  m.position_m[0] = -0.2;
  m.position_m[1] = 0.1;
  m.position_m[2] = 1.5;
  m.orientation_wxyz[0] = 0.5;
  m.orientation_wxyz[1] = 0.5;
  m.orientation_wxyz[2] = -0.5;
  m.orientation_wxyz[3] = 0.5;
  return m;
}

// Field-by-field comparison, so a failure names the field (doubles compared bit-exactly: LCM
// carries them unchanged).
inline void expectSame(const lcmt_pose& a, const lcmt_pose& b) {
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(a.exposure_utime, b.exposure_utime);
  EXPECT_EQ(a.available_utime, b.available_utime);
  EXPECT_EQ(a.publish_utime, b.publish_utime);
  EXPECT_EQ(a.publish_wall_utime, b.publish_wall_utime);
  EXPECT_EQ(a.camera_id, b.camera_id);
  EXPECT_EQ(a.target_id, b.target_id);
  EXPECT_EQ(a.target_kind, b.target_kind);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(a.position_m[i], b.position_m[i]) << i;
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a.orientation_wxyz[i], b.orientation_wxyz[i]) << i;
  EXPECT_EQ(a.covariance_valid, b.covariance_valid);
  for (int i = 0; i < 36; ++i) EXPECT_EQ(a.covariance[i], b.covariance[i]) << i;
  EXPECT_EQ(a.reprojection_error_px, b.reprojection_error_px);
  EXPECT_EQ(a.corner_count, b.corner_count);
  EXPECT_EQ(a.flags, b.flags);
  EXPECT_EQ(a.processing_us, b.processing_us);
  EXPECT_EQ(a.ambiguity, b.ambiguity);
  EXPECT_EQ(a.tag_count, b.tag_count);
  for (int i = 0; i < lcmt_pose::MAX_TAGS; ++i) EXPECT_EQ(a.tag_ids[i], b.tag_ids[i]) << i;
}

inline void expectSame(const lcmt_status& a, const lcmt_status& b) {
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.wall_utime, b.wall_utime);
  EXPECT_EQ(a.camera_id, b.camera_id);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.interval_us, b.interval_us);
  EXPECT_EQ(a.frames_received, b.frames_received);
  EXPECT_EQ(a.frames_dropped, b.frames_dropped);
  EXPECT_EQ(a.frames_errored, b.frames_errored);
  EXPECT_EQ(a.poses_published, b.poses_published);
  EXPECT_EQ(a.frame_rate_hz, b.frame_rate_hz);
  EXPECT_EQ(a.pose_rate_hz, b.pose_rate_hz);
  EXPECT_EQ(a.latency_count, b.latency_count);
  EXPECT_EQ(a.latency_p50_us, b.latency_p50_us);
  EXPECT_EQ(a.latency_p99_us, b.latency_p99_us);
  EXPECT_EQ(a.latency_max_us, b.latency_max_us);
  EXPECT_EQ(a.num_targets, b.num_targets);
  for (int i = 0; i < 16; ++i) {
    EXPECT_EQ(a.target_id[i], b.target_id[i]) << i;
    EXPECT_EQ(a.target_found_rate[i], b.target_found_rate[i]) << i;
  }
  EXPECT_EQ(a.time_in_state_us, b.time_in_state_us);
  EXPECT_EQ(a.camera_losses, b.camera_losses);
  EXPECT_EQ(a.camera_reopens, b.camera_reopens);
  EXPECT_EQ(a.camera_open_failures, b.camera_open_failures);
  EXPECT_EQ(a.camera_last_errno, b.camera_last_errno);
  EXPECT_EQ(a.camera_retry_in_us, b.camera_retry_in_us);
  EXPECT_EQ(a.detection_cpu_share, b.detection_cpu_share);
  EXPECT_EQ(a.detections_run, b.detections_run);
  EXPECT_EQ(a.detections_skipped, b.detections_skipped);
}

inline void expectSame(const lcmt_truth& a, const lcmt_truth& b) {
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(a.exposure_utime, b.exposure_utime);
  EXPECT_EQ(a.camera_id, b.camera_id);
  EXPECT_EQ(a.target_id, b.target_id);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(a.position_m[i], b.position_m[i]) << i;
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a.orientation_wxyz[i], b.orientation_wxyz[i]) << i;
}

// Encodes @p msg into a vector of exactly its encoded size (test-side convenience; allocates).
template <typename Message>
std::vector<uint8_t> encodeToVector(const Message& msg) {
  std::vector<uint8_t> out(static_cast<std::size_t>(msg.getEncodedSize()));
  const int n = msg.encode(out.data(), 0, static_cast<int>(out.size()));
  EXPECT_EQ(n, static_cast<int>(out.size()));
  return out;
}

}  // namespace edgetrack::test
