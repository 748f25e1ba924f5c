// SPDX-License-Identifier: Apache-2.0
// The loop-video test's scene on disk: frames (PGM), their ground truth and the host's poses.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/pose.h"

namespace edgetrack::test {

/// One line of truth.txt or host_poses.txt: frame index, found flag, pose (camera frame).
struct PoseRow {
  int frame = 0;
  bool found = false;
  Pose pose;
  double reprojectionErrorPx = 0;
};

struct GrayImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  ///< width * height bytes, no padding
};

/// Binary PGM (P5, maxval 255). Return false and set *error on failure.
bool writePgm(const std::string& path, const uint8_t* data, int width, int height, int stride,
              std::string* error);
bool readPgm(const std::string& path, GrayImage* out, std::string* error);

/// "frame found x y z qw qx qy qz reprojection" per line, full precision.
bool writePoseRows(const std::string& path, const std::vector<PoseRow>& rows, std::string* error);
bool readPoseRows(const std::string& path, std::vector<PoseRow>* rows, std::string* error);

/// Position error in metres and rotation error in degrees between two poses.
double positionErrorM(const Pose& a, const Pose& b);
double rotationErrorDeg(const Pose& a, const Pose& b);

/// The scene's file names inside its folder.
std::string framePath(const std::string& dir, int index);
inline constexpr const char* kTruthFile = "truth.txt";
inline constexpr const char* kHostPosesFile = "host_poses.txt";
inline constexpr const char* kCameraFile = "camera.yaml";

}  // namespace edgetrack::test
