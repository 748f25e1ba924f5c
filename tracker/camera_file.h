// SPDX-License-Identifier: Apache-2.0
// Reads and writes camera intrinsics in the YAML layouts of OpenCV's calibration and of ROS.
#pragma once

#include <optional>
#include <string>

#include "common/camera_model.h"

namespace edgetrack {

/// Loads `image_width`, `image_height`, `camera_matrix` (3x3, no skew) and
/// `distortion_coefficients` (a vector of 4, 5, 8, 12 or 14 values; the first five are
/// k1 k2 p1 p2 k3, a missing k3 is 0, and any further coefficient must be 0 because CameraModel
/// cannot represent the rational or thin-prism terms), in either of two layouts: OpenCV's
/// (`!!opencv-matrix` with `dt` d or f) or ROS's camera_info (matrices as {rows, cols, data},
/// `distortion_model` plumb_bob; `rectification_matrix` and `projection_matrix` are checked for
/// shape, the raw camera matrix is the one used). Other keys (`avg_reprojection_error`,
/// `calibration_time`, `camera_name`, board keys) are ignored. The file must be a regular file of
/// at most 64 KiB, nest at most 32 levels, hold no integer beyond 32 bits and no top-level key
/// twice. Returns nullopt and sets *error (if non-null) to a message naming the file and the key
/// (or line) when the file is missing, unreadable, not YAML/XML, or holds a wrong or non-finite
/// value. Not for the frame path: it allocates.
std::optional<CameraModel> loadCameraFile(const std::string& path, std::string* error);
/// The same from the file's text (at most 64 KiB); `path` stands in for the file name in messages.
std::optional<CameraModel> parseCameraFile(std::string text, const std::string& path,
                                           std::string* error);

/// Writes `model` in the same layout, with `rmsPx` (the calibration's RMS reprojection error,
/// pixels; negative to omit) as `avg_reprojection_error`. Refuses a model that fails
/// CameraModel::validate(). Returns false and sets *error (if non-null) on failure.
bool saveCameraFile(const std::string& path, const CameraModel& model, double rmsPx,
                    std::string* error);

/// Writes `model` in ROS's camera_info layout (what camera_calibration writes and
/// camera_info_manager reads): plumb_bob distortion, an identity rectification and the camera
/// matrix as the projection. `cameraName` must be a plain YAML word (letters, digits, _ -).
/// Refuses a model that fails CameraModel::validate(). Returns false and sets *error on failure.
bool saveRosCameraFile(const std::string& path, const CameraModel& model,
                       const std::string& cameraName, std::string* error);

}  // namespace edgetrack
