// SPDX-License-Identifier: Apache-2.0
// The daemon's configuration file: its schema, its defaults and its validation.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/pose.h"
#include "common/tag_layout.h"
#include "tracker/apriltag.h"
#include "tracker/checkerboard_tracker.h"

namespace edgetrack {

enum class SourceKind { kSim, kV4l2, kLibcamera };

struct SimSourceConfig {
  int width = 1920;
  int height = 1080;
  double verticalFovDeg = 60.0;  ///< the prototype's (Unity's default) camera
  double fps = 30.0;
  bool realtime = true;             ///< pace frames to fps; false renders as fast as it can
  std::string motion = "scripted";  ///< "scripted" (the demo path) or "static"
  double distanceM = 0.3;           ///< depth of the board's centre (scripted: the mean)
  double depthAmplitudeM = 0.04;    ///< scripted: excursion towards and away from the camera
  double lateralAmplitudeM = 0.05;  ///< scripted: sideways excursion (0.6 of it vertically)
  double maxTiltDeg = 25.0;         ///< scripted: pitch and yaw amplitude
  double maxRollDeg = 20.0;         ///< scripted: roll amplitude
  double periodS = 10.0;            ///< scripted: one loop of the path
  double rollDeg = 0, pitchDeg = 0, yawDeg = 0;  ///< static: orientation
  double offsetXM = 0, offsetYM = 0;             ///< static: board centre off the optical axis
  uint64_t frames = 0;                           ///< stop after this many frames; 0 = never
  std::string background = "sky";                ///< "sky" or "flat"
  /// An extrinsics file (fusion/extrinsics.h) placing this camera in a world; resolved relative
  /// to the configuration file. Empty: no world, the paths are in the camera frame (the default).
  /// Set: the paths are in the world frame, each target is rendered at
  /// inverse(worldFromCamera) * worldFromTarget, and world-frame truth is published as well.
  std::string extrinsicsPath;
  std::optional<Pose> worldFromCamera;  ///< as read from extrinsicsPath
  /// "start": simulated time 0 is the daemon's first frame (the default). "monotonic": frames are
  /// exposed on the grid k / fps of CLOCK_MONOTONIC and show the scene at t = their exposure in
  /// seconds, so daemons on one machine's clock show the same world at the same instant.
  std::string timeBase = "start";
  /// Added to every CLOCK_MONOTONIC stamp the daemon publishes (poses, status, truth), to act a
  /// host whose clock is offset from the master's; milliseconds. Rendering is not shifted.
  double clockOffsetMs = 0;
};

/// [source.v4l2]: a V4L2 camera (USB webcams, most CSI bridges with a V4L2 driver).
struct V4l2Settings {
  std::string device;  ///< required: /dev/videoN, a /dev/v4l/by-id name, or card name / bus info
  int width = 640;     ///< pixels; must match the calibration's image size
  int height = 480;
  double fps = 30.0;                 ///< requested; the driver picks the nearest it offers
  std::string pixelFormat = "GREY";  ///< "GREY", "YUYV" or "MJPG"
  int buffers = 4;                   ///< mmap ring size (2..32)
  int input = -1;                    ///< VIDIOC_S_INPUT index; -1 leaves the driver's
  int64_t exposureUs = -1;           ///< >= 0: auto exposure off, this exposure (microseconds)
  int64_t gain = -1;                 ///< >= 0: auto gain off, this gain (the driver's units)
  int stallTimeoutMs = 0;            ///< no frame this long: restart; 0: 5 frame periods, >= 0.5 s
  struct Control {
    std::string name;  ///< a control's name as v4l2-ctl or list-cameras prints it
    int64_t value = 0;
  };
  /// [source.v4l2.controls]: mode switches (names with "auto") first, then by name.
  std::vector<Control> controls;
};

/// [source.libcamera]: a camera through libcamera (CSI cameras on embedded boards).
struct LibcameraSettings {
  std::string cameraId;  ///< libcamera's id; empty: the first camera
  int width = 640;       ///< pixels
  int height = 480;
  std::string pixelFormat = "GREY";  ///< "GREY" (R8), "YUYV", or "NV12" (its luma is used)
  int buffers = 4;
};

/// One [[target]]. A tag target written with `tag_ids = [first, last]` is expanded into one
/// target per tag id, with target ids id, id + 1, ... (a tag's size is configured per id range).
struct TargetConfig {
  uint16_t id = 0;
  std::string kind = "checkerboard";  ///< "checkerboard", "apriltag" or "tag_bundle"
  // kind = "checkerboard"
  int innerCornersX = 9;
  int innerCornersY = 6;
  double squareSizeM = 0.005;
  double marginM = 0.005;  ///< white border around the squares (rendering only)
  /// CheckerboardOptions::detector: "saddle" (ours, the default) or "opencv" (for comparison).
  BoardDetector detector = BoardDetector::kSaddle;
  /// CheckerboardOptions::fastCheck, with detector = "opencv" only: true, a frame without the
  /// board costs milliseconds but squares under ~12 px are not acquired (the 5 mm board beyond
  /// ~0.37 m on a 1080p, 60-degree camera); false reaches ~1 m, at a fraction of a second of a
  /// worker core per full search.
  bool fastCheck = true;
  /// CheckerboardOptions::centredProfilesBelowPx: grid lines closer than this many pixels get
  /// centred edge profiles. 12 (default): boards beyond ~0.4 m; 10000: every board, 13-37 % less
  /// error on near boards under blur and noise, ~0.7 ms more per tracked frame. Kept equal to
  /// CheckerboardOptions' default (config_test checks it) so that this header needs no tracker.
  double centredProfilesBelowPx = 12.0;
  // kind = "apriltag": one tag
  TagFamily family = TagFamily::kTag36h11;
  int tagId = 0;
  double tagSizeM = 0;  ///< edge of the black border's outer square, metres
  double paperM = 0;    ///< white square it is printed on (rendering only); 0: the family's border
  // kind = "tag_bundle": a tagged object described by a layout file
  std::string layoutPath;  ///< resolved relative to the configuration file's folder
  TagLayout layout;        ///< as read from layoutPath
  /// Synthetic source only: added to the target's position on the scripted or static path
  /// (camera frame, metres), so several targets can be shown side by side.
  std::array<double, 3> simOffsetM{};
  /// Synthetic source only: the target is not drawn (its truth still published) while the
  /// simulated time modulo [source.sim] period_s lies in [first, second): hidden from this camera
  /// for a stretch, as an occluder would. Equal values: never hidden.
  std::array<double, 2> simHiddenS{};
};

/// [apriltag]: libapriltag's detector settings and edgetrack's filters, for every tag family in
/// use (one detector per family, shared by all its targets).
/// The daemon's [apriltag] settings where they differ from the detector's own defaults
/// (AprilTagOptions): a higher min_white_black_diff, because 5 costs ~20x more detection CPU on a
/// noisy wall (docs/BENCHMARKS.md), and detection's CPU bounded to a quarter of a core.
AprilTagOptions daemonAprilTagDefaults();

struct LcmConfig {
  std::string url = "udpm://239.255.76.67:7667?ttl=0";
  std::string poseChannel = "EDGETRACK_POSE";
  std::string statusChannel = "EDGETRACK_STATUS";
  std::string truthChannel = "EDGETRACK_TRUTH";  ///< ground truth, synthetic sources only
  /// Ground truth in the world frame, synthetic source with [source.sim] extrinsics only.
  std::string worldTruthChannel = "EDGETRACK_WORLD_TRUTH";
};

/// [snapshot]: a low-rate annotated JPEG of the camera's view on its own channel (lcmt_snapshot),
/// for people watching (edgetrack view); encoded off the frame path by a worker thread.
struct SnapshotConfig {
  bool enabled = false;
  double periodS = 1.0;  ///< at most one snapshot per period
  std::string channel = "EDGETRACK_SNAPSHOT";
  int maxWidth = 640;    ///< pixels: frames wider than this are downscaled to it
  int jpegQuality = 80;  ///< libjpeg quality, 1..100
};

struct DaemonConfig {
  std::string path;  ///< the file it was read from
  uint16_t cameraId = 0;
  std::string calibrationPath;  ///< camera YAML; empty: the synthetic camera's exact intrinsics
  SourceKind source = SourceKind::kSim;
  SimSourceConfig sim;
  V4l2Settings v4l2;
  LibcameraSettings libcamera;
  std::vector<TargetConfig> targets;
  /// [apriltag], read by readAprilTagTable (tracker/apriltag_table.h) as the test bed reads its
  /// presets' table; the family is each target's. What the daemon changes on top (background
  /// detection, still images, the reprojection limit) is applied when the targets are made.
  AprilTagOptions apriltag = daemonAprilTagDefaults();
  LcmConfig lcm;
  SnapshotConfig snapshot;
  double statusPeriodS = 1.0;
  double maxReprojectionPx = 1.0;  ///< poses with a larger RMS reprojection error are not published
  std::string logLevel = "info";
  // Optional real-time settings, applied by edgetrackd at start and on reload (see
  // config/edgetrackd.toml and README.md, "Real time"); the defaults change nothing.
  std::vector<int> cpuAffinity;  ///< CPUs the daemon may run on; empty: any
  int schedPriority = 0;         ///< 1..99: SCHED_FIFO at that priority; 0: normal scheduling
  bool lockMemory = false;       ///< mlockall(MCL_CURRENT | MCL_FUTURE): no page faults to disk
};

/// Reads and validates a configuration file. On failure returns nullopt and sets *error to a
/// message naming the file, the line, the key and why ("edgetrackd.toml:12:
/// target[0].square_size_m: must be > 0, got 0"). Unknown keys are errors: a typo must not silently
/// become a default.
std::optional<DaemonConfig> loadConfig(const std::string& path, std::string* error);
/// The same from text, for tests; `name` stands in for the file name in messages.
std::optional<DaemonConfig> parseConfig(const std::string& text, const std::string& name,
                                        std::string* error);

/// The effective configuration, every default filled in, as TOML that loadConfig accepts.
std::string formatConfig(const DaemonConfig& config);

}  // namespace edgetrack
