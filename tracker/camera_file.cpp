// SPDX-License-Identifier: Apache-2.0
// Reads and writes camera intrinsics in the YAML layout of OpenCV's calibration samples.
#include "tracker/camera_file.h"

#include <cmath>
#include <ctime>
#include <filesystem>
#include <system_error>

#include <fmt/format.h>
#include <opencv2/core.hpp>

namespace edgetrack {
namespace {

void setError(std::string* error, std::string message) {
  if (error != nullptr) *error = std::move(message);
}

// Reads an integer key, refusing a missing key or a non-integer value (FileStorage would silently
// turn both into 0 or a truncated real).
std::string readInt(const cv::FileStorage& fs, const char* key, int* value) {
  const cv::FileNode node = fs[key];
  if (node.empty() || node.isNone()) return fmt::format("{}: missing", key);
  if (!node.isInt()) return fmt::format("{}: must be an integer", key);
  *value = static_cast<int>(node);
  return {};
}

std::string readMatrix(const cv::FileStorage& fs, const char* key, cv::Mat* value) {
  const cv::FileNode node = fs[key];
  if (node.empty() || node.isNone()) return fmt::format("{}: missing", key);
  if (!node.isMap()) return fmt::format("{}: must be an !!opencv-matrix", key);
  cv::Mat m;
  node >> m;
  if (m.empty()) return fmt::format("{}: must be a non-empty !!opencv-matrix", key);
  if (m.channels() != 1) return fmt::format("{}: must have one channel", key);
  m.convertTo(*value, CV_64F);
  for (int r = 0; r < value->rows; ++r) {
    for (int c = 0; c < value->cols; ++c) {
      const double v = value->at<double>(r, c);
      if (!std::isfinite(v))
        return fmt::format("{}: element ({}, {}) must be finite, got {}", key, r, c, v);
    }
  }
  return {};
}

std::string parseCamera(const cv::FileStorage& fs, CameraModel* model) {
  CameraModel m;
  if (auto e = readInt(fs, "image_width", &m.width); !e.empty()) return e;
  if (auto e = readInt(fs, "image_height", &m.height); !e.empty()) return e;

  cv::Mat k;
  if (auto e = readMatrix(fs, "camera_matrix", &k); !e.empty()) return e;
  if (k.rows != 3 || k.cols != 3)
    return fmt::format("camera_matrix: must be 3x3, got {}x{}", k.rows, k.cols);
  m.fx = k.at<double>(0, 0);
  m.fy = k.at<double>(1, 1);
  m.cx = k.at<double>(0, 2);
  m.cy = k.at<double>(1, 2);
  if (m.fx <= 0) return fmt::format("camera_matrix: fx must be > 0, got {}", m.fx);
  if (m.fy <= 0) return fmt::format("camera_matrix: fy must be > 0, got {}", m.fy);
  // CameraModel has no skew term; dropping one would bias every pose.
  if (k.at<double>(0, 1) != 0)
    return fmt::format("camera_matrix: skew (row 0, col 1) must be 0, got {}", k.at<double>(0, 1));
  if (k.at<double>(1, 0) != 0 || k.at<double>(2, 0) != 0 || k.at<double>(2, 1) != 0 ||
      k.at<double>(2, 2) != 1)
    return "camera_matrix: must have the form [fx 0 cx; 0 fy cy; 0 0 1]";

  cv::Mat d;
  if (auto e = readMatrix(fs, "distortion_coefficients", &d); !e.empty()) return e;
  const int n = static_cast<int>(d.total());
  if ((d.rows != 1 && d.cols != 1) || (n != 4 && n != 5 && n != 8 && n != 12 && n != 14))
    return fmt::format(
        "distortion_coefficients: must be a vector of 4, 5, 8, 12 or 14 values, got {}x{}", d.rows,
        d.cols);
  const double* values = d.ptr<double>();  // continuous: convertTo allocated it
  for (int i = 0; i < n; ++i) {
    if (i < 5) {
      m.distortion[static_cast<std::size_t>(i)] = values[i];
    } else if (values[i] != 0) {
      return fmt::format(
          "distortion_coefficients: coefficient {} is {}, but only k1 k2 p1 p2 k3 are supported "
          "(calibrate without the rational and thin-prism models)",
          i, values[i]);
    }
  }
  if (auto e = m.validate(); !e.empty()) return e;
  *model = m;
  return {};
}

}  // namespace

std::optional<CameraModel> loadCameraFile(const std::string& path, std::string* error) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    setError(error, fmt::format("{}: no such file", path));
    return std::nullopt;
  }
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) {
      setError(error, fmt::format("{}: cannot be read as YAML or XML", path));
      return std::nullopt;
    }
    if (!fs.root().isMap()) {
      setError(error, fmt::format("{}: top level must be a mapping", path));
      return std::nullopt;
    }
    CameraModel model;
    if (auto e = parseCamera(fs, &model); !e.empty()) {
      setError(error, fmt::format("{}: {}", path, e));
      return std::nullopt;
    }
    return model;
  } catch (const cv::Exception& e) {
    // FileStorage throws on syntax errors; the message carries OpenCV's line number.
    setError(error, fmt::format("{}: not a valid YAML/XML file: {}", path, e.err));
    return std::nullopt;
  }
}

bool saveCameraFile(const std::string& path, const CameraModel& model, double rmsPx,
                    std::string* error) {
  if (auto e = model.validate(); !e.empty()) {
    setError(error, fmt::format("{}: refusing to save an invalid camera: {}", path, e));
    return false;
  }
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) {
      setError(error, fmt::format("{}: cannot be opened for writing", path));
      return false;
    }
    const std::time_t now = std::time(nullptr);
    char stamp[64] = {};
    std::tm tm{};
    if (localtime_r(&now, &tm) != nullptr) std::strftime(stamp, sizeof stamp, "%c", &tm);
    fs << "calibration_time" << stamp;
    fs << "image_width" << model.width;
    fs << "image_height" << model.height;
    const cv::Matx33d k(model.fx, 0, model.cx, 0, model.fy, model.cy, 0, 0, 1);
    fs << "camera_matrix" << cv::Mat(k);
    cv::Mat d(5, 1, CV_64F);
    for (int i = 0; i < 5; ++i) d.at<double>(i) = model.distortion[static_cast<std::size_t>(i)];
    fs << "distortion_coefficients" << d;
    if (rmsPx >= 0) fs << "avg_reprojection_error" << rmsPx;
    fs.release();
    return true;
  } catch (const cv::Exception& e) {
    setError(error, fmt::format("{}: cannot write: {}", path, e.err));
    return false;
  }
}

}  // namespace edgetrack
