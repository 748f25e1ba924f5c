// SPDX-License-Identifier: Apache-2.0
// decode(): size and fingerprint checks before LCM's decoder, field contracts after it.
#include "transport/decode.h"

#include <cerrno>
#include <cmath>
#include <cstring>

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

}  // namespace edgetrack
