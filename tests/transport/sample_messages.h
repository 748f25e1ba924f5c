// SPDX-License-Identifier: Apache-2.0
// Fully populated example messages for the transport tests, every field distinct and non-zero.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "edgetrack/lcmt_fused_target.hpp"
#include "edgetrack/lcmt_fusion_status.hpp"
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

inline lcmt_fused_target sampleFusedTarget() {
  lcmt_fused_target m{};
  m.sequence = 98765;
  m.target_id = 4242;
  m.state = lcmt_fused_target::STATE_TRACKING;
  m.flags = int32_t{lcmt_fused_target::FLAG_OUT_OF_SEQUENCE} |
            lcmt_fused_target::FLAG_COVARIANCE_ASSIGNED;
  m.utime = 7000123;
  m.publish_utime = 7004567;
  m.measurement_utime = 6990001;
  m.measurement_camera_id = kCameraId;
  m.position_m[0] = 0.5;
  m.position_m[1] = -0.25;
  m.position_m[2] = 1.125;
  m.orientation_wxyz[0] = 0.5;
  m.orientation_wxyz[1] = -0.5;
  m.orientation_wxyz[2] = 0.5;
  m.orientation_wxyz[3] = 0.5;
  m.velocity_mps[0] = 0.01;
  m.velocity_mps[1] = -0.02;
  m.velocity_mps[2] = 0.03;
  m.angular_velocity_radps[0] = -0.1;
  m.angular_velocity_radps[1] = 0.2;
  m.angular_velocity_radps[2] = -0.3;
  for (int i = 0; i < 144; ++i) m.covariance[i] = (i % 13 == 0 ? 1e-4 : 1e-7) * (i + 1);
  for (int i = 0; i < 36; ++i) m.pose_covariance[i] = (i % 7 == 0 ? 2e-4 : 2e-7) * (i + 1);
  m.acceleration_noise = 1.5;
  m.angular_acceleration_noise = 12.5;
  m.acquire_measurements = 3;
  m.coast_after_us = 150000;
  m.lost_after_us = 1000000;
  m.last_accepted_utime = 7000123;
  m.accepted_count = 77;
  m.num_cameras = 2;
  m.camera_ids[0] = kCameraId;
  m.camera_ids[1] = 11;
  return m;
}

inline lcmt_fusion_status sampleFusionStatus() {
  lcmt_fusion_status m{};
  m.sequence = 321;
  m.utime = 9000000;
  m.wall_utime = 1700000009000000LL;
  m.interval_us = 1000100;
  m.num_cameras = 2;
  for (int i = 0; i < 2; ++i) {
    m.camera_id[i] = i == 0 ? kCameraId : 11;
    m.alive[i] = i == 0 ? 1 : 0;
    m.camera_state[i] = lcmt_status::STATE_RUNNING;
    m.since_last_message_us[i] = 20000 + 700000 * i;
    m.pose_rate_hz[i] = 29.5 - i;
    m.clock_valid[i] = 1;
    m.clock_offset_us[i] = -123456.5 + i;
    m.clock_uncertainty_us[i] = 42.25 + i;
    m.clock_drift_ppm[i] = 3.5 - i;
    m.clock_steps[i] = 1 + i;
    m.realtime_steps[i] = 2 + i;
    m.latency_count[i] = 30 - i;
    m.latency_mean_us[i] = 1500.5 + i;
    m.latency_max_us[i] = 4000 + i;
    m.measurements_accepted[i] = 1000 + i;
    m.measurements_rejected[i] = 3 + i;
    m.measurements_out_of_sequence[i] = 5 + i;
    m.measurements_too_late[i] = 1 + i;
    m.measurements_invalid[i] = 2 + i;
    m.measurements_no_clock[i] = 16 + i;
  }
  m.num_targets = 3;
  for (int i = 0; i < 3; ++i) {
    m.target_id[i] = 100 + i;
    m.target_state[i] = static_cast<int8_t>(lcmt_fusion_status::TARGET_TRACKING + i % 2);
    m.since_last_measurement_us[i] = 33000 * (i + 1);
    m.target_num_cameras[i] = 2 - i % 2;
  }
  m.malformed_messages = 4;
  m.unknown_camera_messages = 5;
  m.target_overflow_messages = 6;
  m.publish_failures = 7;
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

inline void expectSame(const lcmt_fused_target& a, const lcmt_fused_target& b) {
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(a.target_id, b.target_id);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.flags, b.flags);
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.publish_utime, b.publish_utime);
  EXPECT_EQ(a.measurement_utime, b.measurement_utime);
  EXPECT_EQ(a.measurement_camera_id, b.measurement_camera_id);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(a.position_m[i], b.position_m[i]) << i;
    EXPECT_EQ(a.velocity_mps[i], b.velocity_mps[i]) << i;
    EXPECT_EQ(a.angular_velocity_radps[i], b.angular_velocity_radps[i]) << i;
  }
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a.orientation_wxyz[i], b.orientation_wxyz[i]) << i;
  for (int i = 0; i < 144; ++i) EXPECT_EQ(a.covariance[i], b.covariance[i]) << i;
  for (int i = 0; i < 36; ++i) EXPECT_EQ(a.pose_covariance[i], b.pose_covariance[i]) << i;
  EXPECT_EQ(a.acceleration_noise, b.acceleration_noise);
  EXPECT_EQ(a.angular_acceleration_noise, b.angular_acceleration_noise);
  EXPECT_EQ(a.acquire_measurements, b.acquire_measurements);
  EXPECT_EQ(a.coast_after_us, b.coast_after_us);
  EXPECT_EQ(a.lost_after_us, b.lost_after_us);
  EXPECT_EQ(a.last_accepted_utime, b.last_accepted_utime);
  EXPECT_EQ(a.accepted_count, b.accepted_count);
  EXPECT_EQ(a.num_cameras, b.num_cameras);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(a.camera_ids[i], b.camera_ids[i]) << i;
}

inline void expectSame(const lcmt_fusion_status& a, const lcmt_fusion_status& b) {
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(a.utime, b.utime);
  EXPECT_EQ(a.wall_utime, b.wall_utime);
  EXPECT_EQ(a.interval_us, b.interval_us);
  EXPECT_EQ(a.num_cameras, b.num_cameras);
  for (int i = 0; i < 16; ++i) {
    EXPECT_EQ(a.camera_id[i], b.camera_id[i]) << i;
    EXPECT_EQ(a.alive[i], b.alive[i]) << i;
    EXPECT_EQ(a.camera_state[i], b.camera_state[i]) << i;
    EXPECT_EQ(a.since_last_message_us[i], b.since_last_message_us[i]) << i;
    EXPECT_EQ(a.pose_rate_hz[i], b.pose_rate_hz[i]) << i;
    EXPECT_EQ(a.clock_valid[i], b.clock_valid[i]) << i;
    EXPECT_EQ(a.clock_offset_us[i], b.clock_offset_us[i]) << i;
    EXPECT_EQ(a.clock_uncertainty_us[i], b.clock_uncertainty_us[i]) << i;
    EXPECT_EQ(a.clock_drift_ppm[i], b.clock_drift_ppm[i]) << i;
    EXPECT_EQ(a.clock_steps[i], b.clock_steps[i]) << i;
    EXPECT_EQ(a.realtime_steps[i], b.realtime_steps[i]) << i;
    EXPECT_EQ(a.latency_count[i], b.latency_count[i]) << i;
    EXPECT_EQ(a.latency_mean_us[i], b.latency_mean_us[i]) << i;
    EXPECT_EQ(a.latency_max_us[i], b.latency_max_us[i]) << i;
    EXPECT_EQ(a.measurements_accepted[i], b.measurements_accepted[i]) << i;
    EXPECT_EQ(a.measurements_rejected[i], b.measurements_rejected[i]) << i;
    EXPECT_EQ(a.measurements_out_of_sequence[i], b.measurements_out_of_sequence[i]) << i;
    EXPECT_EQ(a.measurements_too_late[i], b.measurements_too_late[i]) << i;
    EXPECT_EQ(a.measurements_invalid[i], b.measurements_invalid[i]) << i;
    EXPECT_EQ(a.measurements_no_clock[i], b.measurements_no_clock[i]) << i;
  }
  EXPECT_EQ(a.num_targets, b.num_targets);
  for (int i = 0; i < 32; ++i) {
    EXPECT_EQ(a.target_id[i], b.target_id[i]) << i;
    EXPECT_EQ(a.target_state[i], b.target_state[i]) << i;
    EXPECT_EQ(a.since_last_measurement_us[i], b.since_last_measurement_us[i]) << i;
    EXPECT_EQ(a.target_num_cameras[i], b.target_num_cameras[i]) << i;
  }
  EXPECT_EQ(a.malformed_messages, b.malformed_messages);
  EXPECT_EQ(a.unknown_camera_messages, b.unknown_camera_messages);
  EXPECT_EQ(a.target_overflow_messages, b.target_overflow_messages);
  EXPECT_EQ(a.publish_failures, b.publish_failures);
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
