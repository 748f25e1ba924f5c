// SPDX-License-Identifier: Apache-2.0
// Test-bed presets: which poses to photograph, how realistically, and the targets to meet.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "common/camera_model.h"
#include "common/pose.h"
#include "common/tag_layout.h"
#include "sim_source/renderer.h"
#include "sim_source/sensor_model.h"
#include "tracker/apriltag.h"
#include "tracker/board.h"
#include "tracker/checkerboard_tracker.h"

namespace edgetrack::testbed {

/// The variable one block of a preset sweeps. kRandom draws every pose variable from its range.
/// kEmpty: `steps` frames with no target at all (SweepBlock::scene says what they show), for
/// counting false detections.
enum class SweepAxis : uint8_t { kRepeat, kDistance, kRoll, kPitch, kYaw, kRandom, kEmpty };
const char* sweepAxisName(SweepAxis axis);

/// One block of samples: `steps` values of `vary` from `from` to `to` (metres for distance,
/// degrees for angles; repeat: `steps` copies), each at positionsX x positionsY board centres
/// spread across the frame (the whole board kept in view), the other variables fixed.
struct SweepBlock {
  SweepAxis vary = SweepAxis::kRepeat;
  double from = 0;
  double to = 0;
  int steps = 1;
  double distanceM = 0.3;
  double rollDeg = 0;
  double pitchDeg = 0;
  double yawDeg = 0;
  int positionsX = 1;
  int positionsY = 1;
  /// kRandom only: ranges [lo, hi] of each variable; the board centre anywhere in view.
  std::array<double, 2> distanceRangeM{0.15, 0.3};
  std::array<double, 2> rollRangeDeg{0, 0};
  std::array<double, 2> pitchRangeDeg{0, 0};
  std::array<double, 2> yawRangeDeg{0, 0};
  /// kEmpty only: "blank" (a flat grey of random level), "noise" (mid grey under strong sensor
  /// noise of noiseSigma) or "clutter" (fresh clutter per frame, under the profile's sensor).
  std::string scene = "blank";
  double noiseSigma = 20;
};

/// What the preset photographs.
enum class TargetType : uint8_t {
  kBoard,  ///< the checkerboard of Preset::boardText, CheckerboardTracker
  kTag,    ///< one AprilTag (Preset::tag), makeAprilTagTracker; truth in the tag frame
  kCube,   ///< a tagged cube (Preset::cube), makeTagBundleTracker; truth in the object frame
  kNone,   ///< nothing (kEmpty blocks only): detectors of Preset::falseFamilies count ghosts
};
const char* targetTypeName(TargetType type);

/// A single tag ([tag] in a preset).
struct TagSpec {
  TagFamily family = TagFamily::kTag36h11;
  int tagId = 0;
  double sizeM = 0.05;
  double paperM = 0;  ///< 0: the family's printed ratio plus one more cell of white
};

/// A tagged cube ([cube] in a preset, as in presets/objects/*.toml).
struct CubeSpec {
  TagFamily family = TagFamily::kTag36h11;
  double edgeM = 0.05;
  double tagSizeM = 0.04;
  int firstId = 0;
};

/// Everything about how a sample is photographed besides its pose; recorded per sample.
struct Realism {
  SensorEffects sensor;
  bool motionBlurRandomAngle = false;  ///< a fresh direction per sample (from its seed)
  std::array<double, 5> distortion{};  ///< k1 k2 p1 p2 k3 of the camera (the tracker knows them)
  std::string background = "flat";     ///< "flat", "sky" or "clutter" (fresh clutter per sample)
  std::array<double, 3> lightDirection{0.0, 0.0, 1.0};  ///< camera frame, travel direction
  double ambient = 0.3;
  double diffuse = 0.7;
  int supersamples = 2;
};

/// The profiles a preset can be run under: "clean" (exact rendering, no sensor) and "realistic"
/// (a cheap 1080p USB camera: noise, soft focus, a little motion, barrel distortion, clutter,
/// light from the side).
Realism realismProfile(const std::string& profile);
bool isProfileName(const std::string& profile);

/// Bounds a sweep must stay within; infinity (or -1 for counts) means not checked.
struct Targets {
  static constexpr double kNone = std::numeric_limits<double>::infinity();
  double maxRmsXMm = kNone;  ///< position error RMS per sweep point
  double maxRmsYMm = kNone;
  double maxRmsZMm = kNone;
  double maxRmsAngleDeg = kNone;     ///< per axis (roll, pitch, yaw), per sweep point ...
  double angleLimitDeg = 180;        ///< ... at points whose angle |value| is at most this
  double minDetectionRate = 0;       ///< over the whole sweep (found / samples)
  int maxFlipped = -1;               ///< samples whose pose turned by more than 90 degrees
  double maxRepeatSpreadMm = kNone;  ///< largest difference between repeats of one pose
  /// Position error (length of the 3-D error) RMS per sweep point at points whose distance is at
  /// most positionLimitDistanceM (every point of a sweep not over distance).
  double maxRmsPositionMm = kNone;
  double positionLimitDistanceM = kNone;
  /// Worst single sample: length of the position error, total angle of the orientation error.
  double maxErrorMm = kNone;
  double maxErrorDeg = kNone;
  /// An error above this many degrees counts as flipped (a board's wrong origin: 90; a tag's
  /// other IPPE solution is off by about twice its tilt, so tag presets use a few degrees).
  double flipAngleDeg = 90;
  int maxLost = -1;             ///< samples without a pose (a sequence's lost frames)
  int maxFalseDetections = -1;  ///< posed detections on kEmpty frames, first of falseFamilies
  int maxFalseBoards = -1;      ///< boards found on kEmpty frames (Preset::falseBoard)
};

struct Preset {
  std::string name;
  std::string description;
  std::string profile = "clean";
  std::vector<SweepBlock> blocks;
  Realism realism;
  TargetType target = TargetType::kBoard;
  std::string boardText = "9x6:0.005";
  TagSpec tag;
  CubeSpec cube;
  /// kNone: the families whose detectors count false detections (every id of each configured);
  /// the first is the one maxFalseDetections bounds, the others are for contrast.
  std::vector<TagFamily> falseFamilies{TagFamily::kTag36h11};
  /// kNone: also a checkerboard tracker of this board, with the daemon's default options,
  /// counting the boards it would publish ("" or empty false_families: only the other).
  std::string falseBoardText;
  AprilTagOptions apriltag;  ///< [apriltag]: the detector's knobs for tag and cube presets
  /// false: every sample is a fresh sighting (the tracker is reset before it). true: each block
  /// (and each screen position of it) is one continuous sequence through one tracker instance,
  /// in order, so tracking mode is what is measured; blocks run on different workers.
  bool sequence = false;
  /// CheckerboardOptions::detector: "saddle" (ours, the default) or "opencv".
  BoardDetector detector = BoardDetector::kSaddle;
  /// CheckerboardOptions::fastCheck (detector = "opencv" only); off lets OpenCV's detector reach
  /// squares under ~12 px (far).
  bool fastCheck = true;
  /// CheckerboardOptions::centredProfilesBelowPx (the daemon's default unless set).
  double centredProfilesBelowPx = CheckerboardOptions{}.centredProfilesBelowPx;
  double solveTimeoutS = 5;  ///< a sample still solving after this is killed: "timeout"
  uint64_t seed = 1;
  Targets targets;
};

/// One photograph of the sweep.
struct Sample {
  uint32_t index = 0;
  SweepAxis varied = SweepAxis::kRepeat;
  double value = 0;  ///< of the varied variable (repeat: the repeat number)
  double distanceM = 0;
  double uPx = 0;  ///< where the board's centre is put in the image
  double vPx = 0;
  double rollDeg = 0;
  double pitchDeg = 0;
  double yawDeg = 0;
  Pose truth;  ///< board frame -> camera frame
  /// Between the line of sight to the target's centre and the target's +z (into the pattern):
  /// 0 facing the camera, 90 edge-on, beyond 90 seen from behind. NaN for cubes and empty frames.
  double viewAngleDeg = std::numeric_limits<double>::quiet_NaN();
  uint64_t seed = 0;
  double motionBlurAngleDeg = 0;
  uint32_t clutterSeed = 0;
  uint32_t lane = 0;       ///< samples of one lane run in order on one worker (Preset::sequence)
  bool laneStart = true;   ///< the first of its lane: the tracker is reset before it
  double greyLevel = 0.5;  ///< kEmpty "blank" / "noise": the flat background's level
};

/// Names of the built-in presets (presets/*.toml, compiled in).
std::vector<std::string> builtinPresetNames();
/// A built-in preset by name, or nullopt with *error listing the names.
std::optional<Preset> builtinPreset(const std::string& name, std::string* error);
/// Reads a preset file; errors name the file, line and key. Unknown keys are errors.
std::optional<Preset> loadPresetFile(const std::string& path, std::string* error);
std::optional<Preset> parsePreset(const std::string& text, const std::string& name,
                                  std::string* error);

/// The tag layout a cube preset photographs and tracks.
TagLayout presetCubeLayout(const Preset& preset);
/// The tag a tag preset photographs, with its paper resolved.
AprilTagPattern presetTagPattern(const Preset& preset);

/// The camera of the test bed (the prototype's) with the preset's distortion.
CameraModel presetCamera(const Preset& preset);
/// Every sample of the preset, in order, with its true pose.
std::vector<Sample> expandPreset(const Preset& preset, const CameraModel& camera,
                                 const BoardSpec& board);

/// Places every block's board at x by y positions across the frame instead of the preset's own
/// (`edgetrack sweep --positions`): a denser screen grid for a figure the preset's 36 places
/// leave noisy. Blocks that place the board at random, or show none, are left as they are.
/// Returns false (and changes nothing) unless 1 <= x, y <= 100.
bool overridePositions(Preset& preset, int x, int y);

}  // namespace edgetrack::testbed
