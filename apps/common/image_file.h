// SPDX-License-Identifier: Apache-2.0
// Reads a still image file as 8-bit grey, refusing a corrupt or truncated one.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "capture/mjpeg_decoder.h"

namespace edgetrack {

/// Reads `path` as 8-bit grey. A JPEG is decoded by `jpeg` (the caller still owns it), with
/// libjpeg's warnings ("Corrupt JPEG data", "Premature end of data segment") taken as failures:
/// OpenCV's imread would pass on the half-decoded picture as good. Other formats go to OpenCV.
/// Returns an empty Mat and sets *error to why (without the path) for a missing, unreadable,
/// corrupt, truncated or non-image file. Not for the frame path: it allocates.
cv::Mat readGrayImage(const std::string& path, MjpegDecoder& jpeg, std::string* error);

}  // namespace edgetrack
