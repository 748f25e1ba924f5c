// SPDX-License-Identifier: Apache-2.0
// A camera's pose in the world frame, its file, and the mapping of camera-frame poses into it.
#include "fusion/extrinsics.h"

#include <array>
#include <cmath>
#include <filesystem>
#include <system_error>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <opencv2/core.hpp>

#include "common/file_storage.h"
#include "common/text_file.h"

namespace edgetrack {
namespace {

constexpr double kUnitNormTolerance = 1e-6;
// An extrinsics file is a few hundred bytes.
constexpr std::size_t kMaxExtrinsicsFileBytes = 64 * 1024;

void setError(std::string* error, std::string message) {
  if (error != nullptr) *error = std::move(message);
}

bool isNumber(const cv::FileNode& node) { return node.isInt() || node.isReal(); }

template <int N>
std::string readVector(const cv::FileNode& root, const char* key, std::array<double, N>* out) {
  const cv::FileNode node = root[key];
  if (node.empty() || node.isNone()) return fmt::format("{}: missing", key);
  if (!node.isSeq() || node.size() != static_cast<std::size_t>(N))
    return fmt::format("{}: must be a list of {} numbers", key, N);
  for (int i = 0; i < N; ++i) {
    const cv::FileNode e = node[i];
    if (!isNumber(e)) return fmt::format("{}: element {} must be a number", key, i);
    (*out)[static_cast<std::size_t>(i)] = static_cast<double>(e);
    if (!std::isfinite((*out)[static_cast<std::size_t>(i)]))
      return fmt::format("{}: element {} must be finite", key, i);
  }
  return {};
}

std::string readString(const cv::FileNode& root, const char* key, std::string* out) {
  const cv::FileNode node = root[key];
  if (node.empty() || node.isNone()) return fmt::format("{}: missing", key);
  if (!node.isString()) return fmt::format("{}: must be a string", key);
  *out = static_cast<std::string>(node);
  return {};
}

std::string parse(const cv::FileNode& root, Extrinsics* out) {
  static constexpr std::array<const char*, 6> kKeys = {
      "camera_id", "date", "method", "position_m", "orientation_wxyz", "covariance"};
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string name = (*it).name();
    bool known = false;
    for (const char* k : kKeys) known = known || name == k;
    if (!known) return fmt::format("{}: unknown key", name);
  }

  Extrinsics e;
  const cv::FileNode id = root["camera_id"];
  if (id.empty() || id.isNone()) return "camera_id: missing";
  if (!id.isInt()) return "camera_id: must be an integer";
  e.cameraId = static_cast<int>(id);
  if (auto m = readString(root, "date", &e.date); !m.empty()) return m;
  if (auto m = readString(root, "method", &e.method); !m.empty()) return m;

  std::array<double, 3> t{};
  if (auto m = readVector<3>(root, "position_m", &t); !m.empty()) return m;
  std::array<double, 4> q{};
  if (auto m = readVector<4>(root, "orientation_wxyz", &q); !m.empty()) return m;
  e.worldFromCamera.positionM = Eigen::Vector3d(t[0], t[1], t[2]);
  e.worldFromCamera.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  const double norm = e.worldFromCamera.orientation.norm();
  if (std::abs(norm - 1) > kUnitNormTolerance)
    return fmt::format("orientation_wxyz: must be a unit quaternion, norm is {}", norm);
  e.worldFromCamera.orientation.normalize();

  const cv::FileNode cov = root["covariance"];
  if (!cov.empty() && !cov.isNone()) {
    if (!cov.isMap()) return "covariance: must be a 6x6 !!opencv-matrix";
    cv::Mat m;
    if (auto r = readFileStorageMatrix(cov, "covariance", 6, &m); !r.empty()) return r;
    if (m.rows != 6 || m.cols != 6)
      return fmt::format("covariance: must be a 6x6 !!opencv-matrix, got {}x{}", m.rows, m.cols);
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) e.covariance(r, c) = m.at<double>(r, c);
  }
  if (auto m = e.validate(); !m.empty()) return m;
  *out = std::move(e);
  return {};
}

}  // namespace

std::string Extrinsics::validate() const {
  const double norm = worldFromCamera.orientation.norm();
  if (!std::isfinite(norm) || std::abs(norm - 1) > kUnitNormTolerance)
    return fmt::format("orientation_wxyz: must be a unit quaternion, norm is {}", norm);
  if (!worldFromCamera.positionM.allFinite()) return "position_m: must be finite";
  if (!covariance.allFinite()) return "covariance: must be finite";
  const double scale = std::max(1e-300, covariance.cwiseAbs().maxCoeff());
  if ((covariance - covariance.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
    return "covariance: must be symmetric";
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(covariance, Eigen::EigenvaluesOnly);
  if (eig.eigenvalues().minCoeff() < -1e-12 * scale)
    return fmt::format("covariance: must be positive semi-definite, smallest eigenvalue is {}",
                       eig.eigenvalues().minCoeff());
  return {};
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

PoseWithCovariance toWorld(const Extrinsics& extrinsics, const Pose& cameraFromTarget,
                           const Matrix6d& covarianceCamera) {
  const Eigen::Matrix3d r = extrinsics.worldFromCamera.orientation.normalized().toRotationMatrix();
  const Eigen::Vector3d lever = r * cameraFromTarget.positionM;
  PoseWithCovariance out;
  out.pose.positionM = lever + extrinsics.worldFromCamera.positionM;
  out.pose.orientation =
      (extrinsics.worldFromCamera.orientation * cameraFromTarget.orientation).normalized();

  Matrix6d jm = Matrix6d::Zero();
  jm.topLeftCorner<3, 3>() = r;
  jm.bottomRightCorner<3, 3>() = r;
  Matrix6d je = Matrix6d::Identity();
  je.topRightCorner<3, 3>() = -skew(lever);
  out.covariance =
      jm * covarianceCamera * jm.transpose() + je * extrinsics.covariance * je.transpose();
  // Symmetric by construction up to rounding; keep it exactly so for the filter's gating.
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose()).eval();
  return out;
}

std::optional<Extrinsics> loadExtrinsicsFile(const std::string& path, std::string* error) {
  std::string text;
  if (!readBoundedTextFile(path, kMaxExtrinsicsFileBytes, &text, error)) return std::nullopt;
  Extrinsics e;
  std::string why = readFileStorageText(std::move(text), path, kMaxExtrinsicsFileBytes,
                                        [&](const cv::FileNode& root) { return parse(root, &e); });
  if (why.find("not a valid YAML") != std::string::npos) {
    // OpenCV's reader refuses unquoted text that starts like a number (a date): say so, as its
    // own message ("Incorrect indentation") does not.
    why += " (quote text values that start with a digit, such as date: \"2026-12-01\")";
  }
  if (!why.empty()) {
    setError(error, std::move(why));
    return std::nullopt;
  }
  return e;
}

bool saveExtrinsicsFile(const std::string& path, const Extrinsics& extrinsics, std::string* error) {
  if (auto m = extrinsics.validate(); !m.empty()) {
    setError(error, fmt::format("{}: refusing to save invalid extrinsics: {}", path, m));
    return false;
  }
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) {
      setError(error, fmt::format("{}: cannot be opened for writing", path));
      return false;
    }
    const Pose& p = extrinsics.worldFromCamera;
    const Eigen::Quaterniond q = p.orientation.normalized();
    fs << "camera_id" << extrinsics.cameraId;
    fs << "date" << extrinsics.date;
    fs << "method" << extrinsics.method;
    fs << "position_m"
       << "[:" << p.positionM.x() << p.positionM.y() << p.positionM.z() << "]";
    fs << "orientation_wxyz"
       << "[:" << q.w() << q.x() << q.y() << q.z() << "]";
    cv::Mat c(6, 6, CV_64F);
    for (int r = 0; r < 6; ++r)
      for (int col = 0; col < 6; ++col) c.at<double>(r, col) = extrinsics.covariance(r, col);
    fs << "covariance" << c;
    fs.release();
    return true;
  } catch (const cv::Exception& e) {
    setError(error, fmt::format("{}: cannot write: {}", path, e.err));
    return false;
  }
}

}  // namespace edgetrack
