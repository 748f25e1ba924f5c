// SPDX-License-Identifier: Apache-2.0
// edgetrack-fuser's configuration file: its schema, its defaults and its validation.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fusion/clock_sync.h"
#include "fusion/extrinsics.h"
#include "fusion/pose_filter.h"

namespace edgetrack {

/// One [[camera]]: an edge daemon whose poses the fuser takes.
struct FuserCameraConfig {
  int32_t cameraId = 0;  ///< the edge daemon's [daemon] camera_id; must match the extrinsics file
  std::string poseChannel = "EDGETRACK_POSE";
  std::string statusChannel = "EDGETRACK_STATUS";
  std::string extrinsicsPath;  ///< absolute (relative paths are resolved against the config file)
  Extrinsics extrinsics;       ///< the file's content, read and validated with the configuration
};

/// Every key of config/fuser.toml, with its default.
struct FuserConfig {
  /// Capacities: the lcmt_fusion_status arrays.
  static constexpr int kMaxCameras = 16;
  static constexpr int kMaxTargets = 32;

  std::string path;  ///< the file it was read from

  // [fuser]
  std::string logLevel = "info";
  /// A camera with no message (pose or status) for this long is reported dead.
  double cameraTimeoutS = 0.5;

  // [lcm]
  std::string lcmUrl = "udpm://239.255.76.67:7667?ttl=0";

  // [output]
  std::string fusedChannel = "EDGETRACK_FUSED";
  std::string statusChannel = "EDGETRACK_FUSION_STATUS";
  double statusPeriodS = 1.0;
  /// Empty: no predicted output. Else every target's state predicted to the present, at
  /// predictedRateHz, on this channel (lcmt_fused_target with FLAG_PREDICTED).
  std::string predictedChannel;
  double predictedRateHz = 1000.0;

  // [filter]
  PoseFilterOptions filter;
  /// Assigned to a pose without a covariance (lcmt_pose.covariance_valid false), camera frame:
  /// one sigma of each position axis and of each rotation axis.
  double defaultPositionSigmaM = 0.005;
  double defaultRotationSigmaRad = 0.02;
  /// Added (squared) to every measurement's diagonal: no measurement is trusted beyond this, which
  /// keeps the filter well conditioned on near-perfect poses (the synthetic camera's).
  double floorPositionSigmaM = 1e-4;
  double floorRotationSigmaRad = 1e-4;

  // [clock]
  ClockSyncOptions clock;

  // [[camera]], in the file's order.
  std::vector<FuserCameraConfig> cameras;
};

/// Parses TOML `text`; `name` stands for the file in messages and relative extrinsics paths are
/// resolved against its folder. On failure returns nullopt with *error as "FILE:LINE: key: why".
/// Extrinsics files are read and validated here. Allocates: for start-up.
std::optional<FuserConfig> parseFuserConfig(const std::string& text, const std::string& name,
                                            std::string* error);
/// Reads and parses a file (at most kMaxTextFileBytes).
std::optional<FuserConfig> loadFuserConfig(const std::string& path, std::string* error);
/// The effective configuration as TOML that parseFuserConfig reads back (extrinsics as paths).
std::string formatFuserConfig(const FuserConfig& config);

}  // namespace edgetrack
