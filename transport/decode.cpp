// SPDX-License-Identifier: Apache-2.0
// decode(): size and fingerprint checks before LCM's decoder, field contracts after it.
#include "transport/decode.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <initializer_list>

namespace edgetrack {

namespace {

// Tolerance on |q| - 1: loose enough for a quaternion normalised in float, tight enough to catch a
// corrupted exponent or high mantissa byte.
constexpr double kUnitQuaternionTolerance = 1e-3;

template <typename Message>
int decodeChecked(const uint8_t* data, std::size_t size, Message* out) {
  if (out == nullptr) return -EINVAL;
  // Fixed-size types: any other length is a truncated or foreign buffer. Checking here also keeps
  // the size within LCM's int maxlen.
  const std::size_t expected = static_cast<std::size_t>(Message{}.getEncodedSize());
  if (size != expected) return -EMSGSIZE;
  if (data == nullptr) return -EINVAL;
  // LCM's decode() gives -1 for both a short buffer and a wrong fingerprint; test the fingerprint
  // (big-endian int64 at the start) ourselves to report which.
  uint64_t hash = 0;
  for (int i = 0; i < 8; ++i) hash = (hash << 8) | data[i];
  if (static_cast<int64_t>(hash) != Message::getHash()) return -EBADMSG;
  const int rc = out->decode(data, 0, static_cast<int>(size));
  if (rc != static_cast<int>(size)) return -EMSGSIZE;
  return 0;
}

bool allFinite(const double* v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

bool isUnitQuaternion(const double* q) {
  if (!allFinite(q, 4)) return false;
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return std::fabs(norm - 1.0) <= kUnitQuaternionTolerance;
}

bool isBoolean(int8_t b) { return b == 0 || b == 1; }

bool isValidPose(const lcmt_pose& m) {
  if (m.sequence < 0 || m.target_id < 0) return false;
  if (m.target_kind < lcmt_pose::KIND_CHECKERBOARD || m.target_kind > lcmt_pose::KIND_TAG_BUNDLE)
    return false;
  if (!allFinite(m.position_m, 3) || !isUnitQuaternion(m.orientation_wxyz)) return false;
  if (!isBoolean(m.covariance_valid) || !allFinite(m.covariance, 36)) return false;
  if (!std::isfinite(m.reprojection_error_px) || m.reprojection_error_px < 0) return false;
  if (m.corner_count < 0) return false;
  if (!std::isfinite(m.processing_us) || m.processing_us < 0) return false;
  if (!std::isfinite(m.ambiguity) || m.ambiguity < 0 || m.ambiguity > 1) return false;
  if (m.tag_count < 0 || m.tag_count > lcmt_pose::MAX_TAGS) return false;
  for (int k = 0; k < lcmt_pose::MAX_TAGS; ++k) {
    if (m.tag_ids[k] < 0 || (k >= m.tag_count && m.tag_ids[k] != 0)) return false;
  }
  return true;
}

bool isValidStatus(const lcmt_status& m) {
  if (m.state < lcmt_status::STATE_STARTING || m.state > lcmt_status::STATE_ERROR) return false;
  if (m.interval_us < 0) return false;
  if (m.frames_received < 0 || m.frames_dropped < 0 || m.frames_errored < 0 ||
      m.poses_published < 0)
    return false;
  if (!std::isfinite(m.frame_rate_hz) || m.frame_rate_hz < 0) return false;
  if (!std::isfinite(m.pose_rate_hz) || m.pose_rate_hz < 0) return false;
  if (m.latency_count < 0 || m.latency_p50_us < 0 || m.latency_p99_us < 0 || m.latency_max_us < 0)
    return false;
  if (m.num_targets < 0 || m.num_targets > lcmt_status::MAX_TARGETS) return false;
  for (int i = 0; i < m.num_targets; ++i) {
    const double rate = m.target_found_rate[i];
    if (!std::isfinite(rate) || rate < 0 || rate > 1) return false;
  }
  if (m.time_in_state_us < 0) return false;
  if (m.camera_losses < 0 || m.camera_reopens < 0 || m.camera_open_failures < 0) return false;
  // errno values are small positive numbers (Linux: below 4096, as in IS_ERR_VALUE).
  if (m.camera_last_errno < 0 || m.camera_last_errno >= 4096) return false;
  if (m.camera_retry_in_us < 0) return false;
  return true;
}

bool isValidTruth(const lcmt_truth& m) {
  if (m.sequence < 0 || m.target_id < 0) return false;
  return allFinite(m.position_m, 3) && isUnitQuaternion(m.orientation_wxyz);
}

bool isValidFusedTarget(const lcmt_fused_target& m) {
  if (m.sequence < 0 || m.target_id < 0) return false;
  if (m.state < lcmt_fused_target::STATE_ACQUIRED || m.state > lcmt_fused_target::STATE_LOST)
    return false;
  if (!allFinite(m.position_m, 3) || !isUnitQuaternion(m.orientation_wxyz)) return false;
  if (!allFinite(m.velocity_mps, 3) || !allFinite(m.angular_velocity_radps, 3)) return false;
  if (!allFinite(m.covariance, 144) || !allFinite(m.pose_covariance, 36)) return false;
  // A variance is never negative; a corrupted sign bit on the diagonal shows here.
  for (int i = 0; i < 12; ++i) {
    if (m.covariance[i * 12 + i] < 0) return false;
  }
  if (!std::isfinite(m.acceleration_noise) || m.acceleration_noise <= 0) return false;
  if (!std::isfinite(m.angular_acceleration_noise) || m.angular_acceleration_noise <= 0)
    return false;
  if (m.acquire_measurements < 1 || m.coast_after_us <= 0 || m.lost_after_us <= m.coast_after_us)
    return false;
  if (m.accepted_count < 0) return false;
  if (m.num_cameras < 0 || m.num_cameras > lcmt_fused_target::MAX_CAMERAS) return false;
  for (int k = 0; k < lcmt_fused_target::MAX_CAMERAS; ++k) {
    if (m.camera_ids[k] < 0 || (k >= m.num_cameras && m.camera_ids[k] != 0)) return false;
  }
  return true;
}

bool isValidFusionStatus(const lcmt_fusion_status& m) {
  if (m.sequence < 0 || m.interval_us < 0) return false;
  if (m.num_cameras < 0 || m.num_cameras > lcmt_fusion_status::MAX_CAMERAS) return false;
  for (int i = 0; i < m.num_cameras; ++i) {
    if (!isBoolean(m.alive[i]) || !isBoolean(m.clock_valid[i])) return false;
    if (m.camera_state[i] < 0 || m.camera_state[i] > lcmt_status::STATE_ERROR) return false;
    if (m.since_last_message_us[i] < -1) return false;
    if (!std::isfinite(m.pose_rate_hz[i]) || m.pose_rate_hz[i] < 0) return false;
    if (!std::isfinite(m.clock_offset_us[i]) || !std::isfinite(m.clock_drift_ppm[i])) return false;
    if (!std::isfinite(m.clock_uncertainty_us[i]) || m.clock_uncertainty_us[i] < 0) return false;
    if (m.clock_steps[i] < 0 || m.realtime_steps[i] < 0 || m.latency_count[i] < 0) return false;
    if (!std::isfinite(m.latency_mean_us[i])) return false;
    for (const int64_t n :
         {m.measurements_accepted[i], m.measurements_rejected[i], m.measurements_out_of_sequence[i],
          m.measurements_too_late[i], m.measurements_invalid[i], m.measurements_no_clock[i]}) {
      if (n < 0) return false;
    }
  }
  if (m.num_targets < 0 || m.num_targets > lcmt_fusion_status::MAX_TARGETS) return false;
  for (int i = 0; i < m.num_targets; ++i) {
    if (m.target_id[i] < 0) return false;
    if (m.target_state[i] < lcmt_fusion_status::TARGET_ACQUIRED ||
        m.target_state[i] > lcmt_fusion_status::TARGET_LOST)
      return false;
    if (m.target_num_cameras[i] < 0 || m.target_num_cameras[i] > lcmt_fusion_status::MAX_CAMERAS)
      return false;
  }
  return m.malformed_messages >= 0 && m.unknown_camera_messages >= 0 &&
         m.target_overflow_messages >= 0 && m.publish_failures >= 0;
}

}  // namespace

int decode(const uint8_t* data, std::size_t size, lcmt_pose* out) {
  const int rc = decodeChecked(data, size, out);
  if (rc < 0) return rc;
  return isValidPose(*out) ? 0 : -EDOM;
}

int decode(const uint8_t* data, std::size_t size, lcmt_status* out) {
  const int rc = decodeChecked(data, size, out);
  if (rc < 0) return rc;
  return isValidStatus(*out) ? 0 : -EDOM;
}

int decode(const uint8_t* data, std::size_t size, lcmt_truth* out) {
  const int rc = decodeChecked(data, size, out);
  if (rc < 0) return rc;
  return isValidTruth(*out) ? 0 : -EDOM;
}

int decode(const uint8_t* data, std::size_t size, lcmt_fused_target* out) {
  const int rc = decodeChecked(data, size, out);
  if (rc < 0) return rc;
  return isValidFusedTarget(*out) ? 0 : -EDOM;
}

int decode(const uint8_t* data, std::size_t size, lcmt_fusion_status* out) {
  const int rc = decodeChecked(data, size, out);
  if (rc < 0) return rc;
  return isValidFusionStatus(*out) ? 0 : -EDOM;
}

}  // namespace edgetrack
