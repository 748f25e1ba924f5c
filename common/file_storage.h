// SPDX-License-Identifier: Apache-2.0
// cv::FileStorage on a small YAML or XML file's text, after refusing what its parsers break on.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

#include <opencv2/core/persistence.hpp>

namespace edgetrack {

/// Parses `text` (a calibration or extrinsics file's contents; `path` names it in messages) with
/// cv::FileStorage and hands the root mapping to `read`. Before FileStorage sees the text it is
/// bounded and scanned, because FileStorage's parsers recurse on nesting (a few KiB of `[`
/// overflow the stack), read an integer beyond 32 bits as its low 32 bits, take the last of two
/// equal keys, and have looped or read through null pointers on a NUL byte, a "---" or an empty
/// key inside the text, and a second XML processing instruction (docs/HARDENING.md). YAML without
/// a "%YAML" line (ROS writes none) is given one. Returns "" when `read` returned "", else
/// "PATH: why" or "PATH:LINE: why". OpenCV's exceptions become refusals.
std::string readFileStorageText(std::string text, const std::string& path, std::size_t maxBytes,
                                const std::function<std::string(const cv::FileNode&)>& read);

/// An integer key, refusing a missing key or a non-integer value (FileStorage would silently
/// turn both into 0 or a truncated real).
std::string readFileStorageInt(const cv::FileNode& parent, const char* key, int* value);

/// The !!opencv-matrix `node` (rows, cols, dt, data) as CV_64F, refusing a dt that is not
/// floating point and, before FileStorage allocates rows x cols, a side beyond `maxSide`; `key`
/// names it in messages. Non-finite values are the caller's to check.
std::string readFileStorageMatrix(const cv::FileNode& node, const char* key, int maxSide,
                                  cv::Mat* value);

}  // namespace edgetrack
