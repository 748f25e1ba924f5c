// SPDX-License-Identifier: Apache-2.0
// Reads and writes camera intrinsics in the YAML layouts of OpenCV's calibration and of ROS.
#include "tracker/camera_file.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <string_view>
#include <system_error>
#include <tuple>
#include <utility>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "common/file_storage.h"
#include "common/text_file.h"

namespace edgetrack {
namespace {

// A calibration file is well under a KiB; its text is bounded and scanned before FileStorage
// parses it (readFileStorageText).
constexpr std::size_t kMaxCameraFileBytes = 64 * 1024;
constexpr int kMaxMatrixSide = 16;  // rows or cols of any matrix

void setError(std::string* error, std::string message) {
  if (error != nullptr) *error = std::move(message);
}

// ROS's camera_info layout: {rows, cols, data} without a type.
std::string readRosMatrix(const cv::FileNode& node, const char* key, cv::Mat* m) {
  int rows = 0, cols = 0;
  if (auto e = readFileStorageInt(node, "rows", &rows); !e.empty())
    return fmt::format("{}.{}", key, e);
  if (auto e = readFileStorageInt(node, "cols", &cols); !e.empty())
    return fmt::format("{}.{}", key, e);
  if (rows < 1 || cols < 1 || rows > kMaxMatrixSide || cols > kMaxMatrixSide) {
    return fmt::format("{}: rows and cols must be in 1..{}, got {}x{}", key, kMaxMatrixSide, rows,
                       cols);
  }
  const cv::FileNode data = node["data"];
  if (!data.isSeq() || data.size() != static_cast<std::size_t>(rows * cols)) {
    return fmt::format("{}.data: must be a list of rows x cols = {} numbers", key, rows * cols);
  }
  *m = cv::Mat(rows, cols, CV_64F);
  int i = 0;
  for (const cv::FileNode& v : data) {
    if (!v.isReal() && !v.isInt()) {
      return fmt::format("{}.data: element {} must be a number", key, i);
    }
    m->at<double>(i / cols, i % cols) = static_cast<double>(v);
    ++i;
  }
  return {};
}

// An OpenCV !!opencv-matrix (with dt) or a ROS matrix (without), as CV_64F with finite values.
std::string readMatrix(const cv::FileNode& root, const char* key, cv::Mat* value) {
  const cv::FileNode node = root[key];
  if (node.empty() || node.isNone()) return fmt::format("{}: missing", key);
  if (!node.isMap()) return fmt::format("{}: must be an !!opencv-matrix", key);
  cv::Mat m;
  if (!node["dt"].empty()) {
    if (auto e = readFileStorageMatrix(node, key, kMaxMatrixSide, &m); !e.empty()) return e;
  } else if (!node["data"].empty()) {
    if (auto e = readRosMatrix(node, key, &m); !e.empty()) return e;
  } else {
    return fmt::format("{}: must be an !!opencv-matrix (rows, cols, dt, data) or rows, cols, data",
                       key);
  }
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

std::string parseCamera(const cv::FileNode& root, CameraModel* model) {
  CameraModel m;
  if (auto e = readFileStorageInt(root, "image_width", &m.width); !e.empty()) return e;
  if (auto e = readFileStorageInt(root, "image_height", &m.height); !e.empty()) return e;

  cv::Mat k;
  if (auto e = readMatrix(root, "camera_matrix", &k); !e.empty()) return e;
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

  // ROS names its model; OpenCV's layout has none and means the same plumb-bob (Brown) model.
  const bool ros = root["camera_matrix"]["dt"].empty();
  const cv::FileNode modelNode = root["distortion_model"];
  if (modelNode.empty() || modelNode.isNone()) {
    if (ros) return "distortion_model: missing (ROS camera_info: plumb_bob)";
  } else if (!modelNode.isString() || modelNode.string() != "plumb_bob") {
    return fmt::format(
        "distortion_model: only plumb_bob (k1 k2 p1 p2 k3) is supported, got {} (calibrate "
        "with the plumb_bob model)",
        modelNode.isString() ? modelNode.string() : std::string("a non-string"));
  }

  cv::Mat d;
  if (auto e = readMatrix(root, "distortion_coefficients", &d); !e.empty()) return e;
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
  // ROS's rectification and projection matrices describe the rectified image; poses come from
  // the raw image, so they are only checked for shape.
  for (const auto& [key, rows, cols] :
       {std::tuple{"rectification_matrix", 3, 3}, std::tuple{"projection_matrix", 3, 4}}) {
    if (root[key].empty()) continue;
    cv::Mat extra;
    if (auto e = readMatrix(root, key, &extra); !e.empty()) return e;
    if (extra.rows != rows || extra.cols != cols)
      return fmt::format("{}: must be {}x{}, got {}x{}", key, rows, cols, extra.rows, extra.cols);
  }
  if (auto e = m.validate(); !e.empty()) return e;
  *model = m;
  return {};
}

}  // namespace

std::optional<CameraModel> loadCameraFile(const std::string& path, std::string* error) {
  std::string text;
  if (!readBoundedTextFile(path, kMaxCameraFileBytes, &text, error)) return std::nullopt;
  return parseCameraFile(std::move(text), path, error);
}

std::optional<CameraModel> parseCameraFile(std::string text, const std::string& path,
                                           std::string* error) {
  CameraModel model;
  const std::string e =
      readFileStorageText(std::move(text), path, kMaxCameraFileBytes,
                          [&](const cv::FileNode& root) { return parseCamera(root, &model); });
  if (!e.empty()) {
    setError(error, e);
    return std::nullopt;
  }
  return model;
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

bool saveRosCameraFile(const std::string& path, const CameraModel& model,
                       const std::string& cameraName, std::string* error) {
  if (auto e = model.validate(); !e.empty()) {
    setError(error, fmt::format("{}: refusing to save an invalid camera: {}", path, e));
    return false;
  }
  if (cameraName.empty() ||
      cameraName.find_first_not_of(
          "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") !=
          std::string::npos) {
    setError(error, fmt::format("{}: camera name \"{}\" must be letters, digits, _ or -", path,
                                cameraName));
    return false;
  }
  const auto& d = model.distortion;
  // {} writes the shortest text that reads back to the same double. The projection matrix is the
  // camera matrix itself: the rectified image keeps the raw image's focal length and centre.
  const std::string text = fmt::format(
      "image_width: {}\nimage_height: {}\ncamera_name: {}\ncamera_matrix:\n  rows: 3\n"
      "  cols: 3\n  data: [{}, 0.0, {}, 0.0, {}, {}, 0.0, 0.0, 1.0]\n"
      "distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n"
      "  data: [{}, {}, {}, {}, {}]\nrectification_matrix:\n  rows: 3\n  cols: 3\n"
      "  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\nprojection_matrix:\n  rows: 3\n"
      "  cols: 4\n  data: [{}, 0.0, {}, 0.0, 0.0, {}, {}, 0.0, 0.0, 0.0, 1.0, 0.0]\n",
      model.width, model.height, cameraName, model.fx, model.cx, model.fy, model.cy, d[0], d[1],
      d[2], d[3], d[4], model.fx, model.cx, model.fy, model.cy);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) {
    setError(error, fmt::format("{}: cannot write: {}", path, std::strerror(errno)));
    return false;
  }
  return true;
}

}  // namespace edgetrack
