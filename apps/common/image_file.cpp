// SPDX-License-Identifier: Apache-2.0
// Reads a still image file as 8-bit grey, refusing a corrupt or truncated one.
#include "apps/common/image_file.h"

#include <cerrno>
#include <cstdint>
#include <filesystem>
#include <system_error>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "common/text_file.h"

namespace edgetrack {
namespace {

// Well above a 16384 x 16384 picture's PNG or JPEG; the bound only keeps a mistaken path to a
// disk image from being read whole.
constexpr std::size_t kMaxImageFileBytes = std::size_t{1} << 30;
constexpr int kMaxSidePx = 16384;

}  // namespace

cv::Mat readGrayImage(const std::string& path, MjpegDecoder& jpeg, std::string* error) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    *error = "no such file";
    return {};
  }
  if (std::filesystem::is_directory(path, ec)) {
    *error = "is a directory";
    return {};
  }
  std::string bytes;
  std::string readError;
  if (!readBoundedTextFile(path, kMaxImageFileBytes, &bytes, &readError)) {
    // readError starts with the path, which the caller names itself.
    *error = readError.substr(readError.find(": ") + 2);
    return {};
  }
  const auto* data = reinterpret_cast<const uint8_t*>(bytes.data());
  if (bytes.size() >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF) {
    int width = 0, height = 0;
    if (jpeg.peekSize(data, bytes.size(), &width, &height) < 0) {
      *error = "cannot decode: not a valid JPEG header";
      return {};
    }
    if (width < 1 || height < 1 || width > kMaxSidePx || height > kMaxSidePx) {
      *error = fmt::format("cannot decode: a {}x{} JPEG, larger than {} pixels a side", width,
                           height, kMaxSidePx);
      return {};
    }
    cv::Mat gray(height, width, CV_8UC1);
    const int rc = jpeg.decodeToGray(data, bytes.size(), gray.data, width, height,
                                     static_cast<int>(gray.step[0]));
    if (rc < 0) {
      *error = "cannot decode: corrupt or truncated JPEG";
      return {};
    }
    return gray;
  }
  cv::Mat image;
  try {
    image = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, bytes.data()),
                         cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    *error = fmt::format("cannot decode: {}", e.what());
    return {};
  }
  if (image.empty()) *error = "cannot read or decode as an image";
  return image;
}

}  // namespace edgetrack
