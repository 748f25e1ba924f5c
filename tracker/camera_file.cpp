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

#include "common/text_file.h"

namespace edgetrack {
namespace {

// A calibration file is well under a KiB; FileStorage parses nesting recursively (a few KiB of
// `[` overflow its stack), reads an integer beyond 32 bits as its low 32 bits, and takes the last
// of two equal keys. So the text is read and scanned here first, and only then parsed.
constexpr std::size_t kMaxCameraFileBytes = 64 * 1024;
constexpr int kMaxFlowNesting = 32;      // open [ and { (or XML elements) at once
constexpr std::size_t kMaxIndent = 128;  // leading spaces and "- " of a line: block nesting
constexpr int kMaxMatrixSide = 16;       // rows or cols of any matrix

void setError(std::string* error, std::string message) {
  if (error != nullptr) *error = std::move(message);
}

bool isSeparator(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ',' || c == '[' || c == ']' ||
         c == '{' || c == '}' || c == ':';
}

// True for an integer literal (digits, an optional sign) beyond 32 bits.
bool outOfIntRange(std::string_view token) {
  std::size_t i = token.empty() || (token[0] != '+' && token[0] != '-') ? 0 : 1;
  if (i == token.size()) return false;
  for (std::size_t j = i; j < token.size(); ++j) {
    if (token[j] < '0' || token[j] > '9') return false;
  }
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(token.data() + i, token.data() + token.size(), v);
  if (ec != std::errc() || end != token.data() + token.size()) return true;
  if (token[0] == '-') v = -v;
  return v > INT32_MAX || v < INT32_MIN;
}

// XML: element nesting, and integers beyond 32 bits in element text.
std::string scanXml(const std::string& text) {
  int depth = 0;
  std::size_t line = 1;
  bool inTag = false;
  std::size_t word = std::string::npos;  // start of the current word of element text
  for (std::size_t i = 0; i <= text.size(); ++i) {
    const char c = i < text.size() ? text[i] : '\0';
    const bool space = c == ' ' || c == '\t' || c == '\n' || c == '\r';
    if (word != std::string::npos && (c == '<' || c == '\0' || space)) {
      const std::string_view token(text.data() + word, i - word);
      if (outOfIntRange(token)) return fmt::format("{}: integer {} is out of range", line, token);
      word = std::string::npos;
    }
    if (i == text.size()) break;
    if (c == '\n') ++line;
    if (c == '<') {
      inTag = true;
      if (i + 1 < text.size()) {
        const char next = text[i + 1];
        if (next == '?' && i != text.find_first_not_of(" \t\r\n")) {
          // Only the declaration: FileStorage's XML parser read through a null pointer on an
          // unterminated "<?xml a=" further in.
          return fmt::format("{}: \"<?\" other than the XML declaration", line);
        }
        if (next == '/') {
          --depth;
        } else if (next != '?' && next != '!' && ++depth > kMaxFlowNesting) {
          return fmt::format("{}: elements nested more than {} deep", line, kMaxFlowNesting);
        }
      }
    } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '>') {
      --depth;
    } else if (c == '>') {
      inTag = false;
    } else if (!inTag && !space && word == std::string::npos) {
      word = i;
    }
  }
  return {};
}

// YAML (and JSON, its flow style): flow nesting, block nesting by indentation, integers beyond
// 32 bits, and a top-level key given twice. Returns "" or "LINE: why".
std::string scanYaml(const std::string& text) {
  std::map<std::string, std::size_t> topKeys;  // key -> first line
  int depth = 0;
  std::size_t line = 1;
  std::size_t i = 0;
  while (i < text.size()) {
    // The start of a line: its indentation, and a top-level key.
    const std::size_t lineStart = i;
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '-')) ++i;
    if (i - lineStart > kMaxIndent) {
      return fmt::format("{}: indented or nested more than {} columns deep", line, kMaxIndent);
    }
    const std::size_t lineEnd = std::min(text.find('\n', lineStart), text.size());
    // "---" starts a document at the start of a line; FileStorage's YAML parser loops for ever on
    // one inside a line after an indented key (" c:l\no---s\n."). Calibration files have none.
    if (std::string_view(text.data() + lineStart, lineEnd - lineStart).find("---", 1) !=
        std::string_view::npos) {
      return fmt::format("{}: \"---\" inside a line", line);
    }
    // An empty key (a line whose first character after its indentation is ':'): FileStorage's
    // YAML parser loops for ever on one after an indented first key (" i:zl6\n:-2\n-2\n").
    if (i < lineEnd && text[i] == ':') return fmt::format("{}: a ':' with no key before it", line);
    if (depth == 0 && i == lineStart && i < lineEnd &&
        std::strchr("#%.[{\"'\r", text[i]) == nullptr) {
      const std::string_view rest(text.data() + i, lineEnd - i);
      for (std::size_t c = rest.find(':'); c != std::string_view::npos; c = rest.find(':', c + 1)) {
        if (c + 1 == rest.size() || rest[c + 1] == ' ' || rest[c + 1] == '\t' ||
            rest[c + 1] == '\r') {
          std::string key(rest.substr(0, c));
          while (!key.empty() && (key.back() == ' ' || key.back() == '\t')) key.pop_back();
          const auto [it, fresh] = topKeys.emplace(key, line);
          if (!fresh) {
            return fmt::format("{}: key {} given twice (first on line {})", line, key, it->second);
          }
          break;
        }
      }
    }
    // The rest of the line, and any quoted scalar that runs on past it.
    while (i < text.size() && text[i] != '\n') {
      const char c = text[i];
      const bool tokenStart = i == 0 || isSeparator(text[i - 1]);
      if (c == '#' && (i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t')) {
        i = lineEnd;
        break;
      }
      if ((c == '"' || c == '\'') && tokenStart) {
        for (++i; i < text.size(); ++i) {
          if (text[i] == '\n') ++line;
          if (c == '"' && text[i] == '\\') {
            ++i;
          } else if (text[i] == c) {
            if (c == '\'' && i + 1 < text.size() && text[i + 1] == '\'') {
              ++i;
            } else {
              break;
            }
          }
        }
        ++i;
        continue;
      }
      if (c == '[' || c == '{') {
        if (++depth > kMaxFlowNesting) {
          return fmt::format("{}: [ and {{ nested more than {} deep", line, kMaxFlowNesting);
        }
      } else if ((c == ']' || c == '}') && depth > 0) {
        --depth;
      } else if (tokenStart && !isSeparator(c)) {
        // A '#' right after a separator (",#") starts no comment here: it is the token's first
        // character, so that the scan moves on past it.
        std::size_t e = i + 1;
        while (e < text.size() && !isSeparator(text[e]) && text[e] != '#') ++e;
        const std::string_view token(text.data() + i, e - i);
        if (outOfIntRange(token)) {
          return fmt::format("{}: integer {} is out of range", line, token);
        }
        i = e;
        continue;
      }
      ++i;
    }
    if (i < text.size()) {
      ++line;
      ++i;
    }
  }
  return {};
}

// Reads an integer key, refusing a missing key or a non-integer value (FileStorage would silently
// turn both into 0 or a truncated real).
std::string readInt(const cv::FileNode& parent, const char* key, int* value) {
  const cv::FileNode node = parent[key];
  if (node.empty() || node.isNone()) return fmt::format("{}: missing", key);
  if (!node.isInt()) return fmt::format("{}: must be an integer", key);
  *value = static_cast<int>(node);
  return {};
}

// ROS's camera_info layout: {rows, cols, data} without a type.
std::string readRosMatrix(const cv::FileNode& node, const char* key, cv::Mat* m) {
  int rows = 0, cols = 0;
  if (auto e = readInt(node, "rows", &rows); !e.empty()) return fmt::format("{}.{}", key, e);
  if (auto e = readInt(node, "cols", &cols); !e.empty()) return fmt::format("{}.{}", key, e);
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
  if (const cv::FileNode dt = node["dt"]; !dt.empty()) {
    // Only floating point: "u" would read the values as bytes (fx 500 becomes 244).
    if (!dt.isString() || (dt.string() != "d" && dt.string() != "f")) {
      return fmt::format("{}: dt must be d or f (floating point)", key);
    }
    // FileStorage allocates rows x cols before it reads the data: a corrupt size must not
    // become gigabytes.
    int rows = 0, cols = 0;
    if (auto e = readInt(node, "rows", &rows); !e.empty()) return fmt::format("{}.{}", key, e);
    if (auto e = readInt(node, "cols", &cols); !e.empty()) return fmt::format("{}.{}", key, e);
    if (rows < 1 || cols < 1 || rows > kMaxMatrixSide || cols > kMaxMatrixSide) {
      return fmt::format("{}: rows and cols must be in 1..{}, got {}x{}", key, kMaxMatrixSide, rows,
                         cols);
    }
    node >> m;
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
  if (auto e = readInt(root, "image_width", &m.width); !e.empty()) return e;
  if (auto e = readInt(root, "image_height", &m.height); !e.empty()) return e;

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
  if (text.size() > kMaxCameraFileBytes) {
    setError(error, fmt::format("{}: {} bytes, more than the {} bytes allowed", path, text.size(),
                                kMaxCameraFileBytes));
    return std::nullopt;
  }
  // FileStorage parses C strings: with a NUL inside, its XML parser read through a null pointer.
  if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
    setError(error, fmt::format("{}:{}: a NUL byte: not a text file", path,
                                1 + std::count(text.begin(), text.begin() + nul, '\n')));
    return std::nullopt;
  }
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  const bool xml = first != std::string::npos && text[first] == '<';
  if (const std::string e = xml ? scanXml(text) : scanYaml(text); !e.empty()) {
    setError(error, fmt::format("{}:{}", path, e));
    return std::nullopt;
  }
  // FileStorage knows a file by its first bytes ("%YAML", "<?xml", "{"); ROS writes YAML without
  // the %YAML line, so it is given one (OpenCV's line numbers then count it too).
  if (!xml && text.compare(first == std::string::npos ? 0 : first, 1, "{") != 0 &&
      text.compare(0, 5, "%YAML") != 0) {
    text.insert(0, "%YAML:1.0\n");
  }
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) {
      setError(error, fmt::format("{}: cannot be read as YAML or XML", path));
      return std::nullopt;
    }
    if (!fs.root().isMap()) {
      setError(error, fmt::format("{}: top level must be a mapping", path));
      return std::nullopt;
    }
    CameraModel model;
    if (auto e = parseCamera(fs.root(), &model); !e.empty()) {
      setError(error, fmt::format("{}: {}", path, e));
      return std::nullopt;
    }
    return model;
  } catch (const cv::Exception& e) {
    // FileStorage throws on syntax errors; the message carries OpenCV's line number.
    setError(error, fmt::format("{}: not a valid YAML/XML file: {}", path, e.err));
    return std::nullopt;
  } catch (const std::exception& e) {
    // FileStorage also lets the standard library's own through (std::length_error from
    // corrupt YAML): the caller gets a refusal, not std::terminate.
    setError(error, fmt::format("{}: not a valid YAML/XML file: {}", path, e.what()));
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
