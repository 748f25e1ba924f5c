// SPDX-License-Identifier: Apache-2.0
// The synthetic camera: renders moving targets into frames with exact ground-truth poses.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "capture/frame_source.h"
#include "common/camera_model.h"
#include "sim_source/renderer.h"
#include "sim_source/tagged_object.h"
#include "sim_source/trajectory.h"

namespace edgetrack {

/// A FrameSource that renders its frames (see Renderer) and attaches each target's true pose.
/// Frame n shows every target at its trajectory's pose at t = n / fps seconds (or, with
/// Config::monotonicTimeBase, at its CLOCK_MONOTONIC exposure time). Targets are
/// checkerboards, single AprilTags and tagged objects (sets of tags, e.g. a cube), in any mix.
///
/// Threading: start() creates an EGL context and dequeue() renders with it; call start(),
/// dequeue(), requeue(), stop() and the destructor from one thread (the frame loop).
class SimSource final : public FrameSource {
 public:
  /// What a target is: which field of Target describes it, and which frame its trajectory
  /// moves and its ground truth reports.
  enum class TargetKind : uint8_t {
    kCheckerboard = 1,  ///< `board`; the board frame (sim_source/renderer.h)
    kAprilTag = 2,      ///< `tag`; the tag frame (common/tag_layout.h), origin at its centre
    kTaggedObject = 3,  ///< `layout`; the layout's object frame (a cube's centre)
  };

  /// One tracked thing in the scene. Examples:
  ///   board:  t.kind = kCheckerboard; t.board = {...};
  ///   tag:    t.kind = kAprilTag; t.tag = {TagFamily::kTag36h11, /*tagId*/ 3, /*sizeM*/ 0.05,
  ///           /*paperM*/ 0.07};
  ///   object: t.kind = kTaggedObject; t.layout = cubeLayout("cube", TagFamily::kTag36h11, 0.05,
  ///           0.04, 0);
  /// Each needs a trajectory; FrameView::truth then holds, under `id`, the pose of that frame.
  struct Target {
    uint16_t id = 0;
    TargetKind kind = TargetKind::kCheckerboard;
    CheckerboardPattern board;  ///< kCheckerboard
    AprilTagPattern tag;        ///< kAprilTag (tagId >= 0)
    /// kTaggedObject: free-standing tags or a tagged cube (taggedObjectProblem() must accept
    /// it); drawn by appendTaggedObject().
    TagLayout layout;
    std::shared_ptr<const Trajectory> trajectory;  ///< required; may be shared between targets
    /// Not drawn (its truth still attached) while the simulated time modulo hiddenPeriodS lies
    /// in [hiddenFromS, hiddenToS): a stretch hidden from this camera, as an occluder would hide
    /// it. hiddenToS <= hiddenFromS: never hidden. hiddenPeriodS <= 0: the times are absolute.
    double hiddenFromS = 0;
    double hiddenToS = 0;
    double hiddenPeriodS = 0;
  };

  struct Config {
    /// The prototype's camera: 1920x1080, 60 degrees vertical FOV, centred, no distortion.
    CameraModel camera = CameraModel::fromVerticalFov(1920, 1080, 60.0);
    /// At most kMaxTargets, distinct ids, together at most kMaxSceneTargets planar targets (a
    /// board or a tag is one, a tagged object one per tag, a cube six).
    std::vector<Target> targets;
    double fps = 30;  ///< frames per second of simulated time
    /// true: pace dequeue() to fps on CLOCK_MONOTONIC like a real camera; a frame whose slot has
    /// passed while the caller was busy is skipped and counted as dropped (a sequence gap).
    /// false: render each frame as soon as it is asked for, never dropping.
    bool realtime = true;
    /// false: frame n shows the scene at t = n / fps (time 0 at start()). true: frames are
    /// exposed on the grid k / fps of CLOCK_MONOTONIC (realtime) and each shows the scene at its
    /// exposure time in seconds, so sources started at different moments on one clock show the
    /// same scene at the same instant; sequence numbers still count from 0.
    bool monotonicTimeBase = false;
    Background background;
    Light light;
    Material material;
    RenderSettings render;
    PixelFormat format = PixelFormat::kGray8;  ///< kGray8 or kRgb8
    uint64_t frameLimit = 0;  ///< frames to deliver before dequeue() returns -EPIPE; 0 = unlimited
    /// Frame buffers in the ring (2..16). One always stays with the source, as a V4L2 driver
    /// keeps one queued, so maxOutstanding() = bufferCount - 1.
    int bufferCount = 3;
  };

  /// Checks the configuration; no EGL work happens until start(). Returns nullptr and sets
  /// *error (if non-null) on an invalid configuration.
  static std::unique_ptr<SimSource> create(Config config, std::string* error);
  ~SimSource() override;

  /// Creates the renderer (first time only) and the frame ring, and starts a fresh stream at
  /// sequence 0, t = 0. Returns 0, -EBUSY if already streaming, -ENODEV if EGL/GL cannot be set
  /// up (lastError() says why), -ENOMEM.
  int start() override;
  void stop() override;
  /// Renders the next frame into a free buffer. timeoutMs < 0 waits as long as pacing needs.
  /// Returns 0, -EAGAIN (realtime: the next frame is not due within timeoutMs; the call has
  /// waited timeoutMs), -EBUSY (maxOutstanding() frames are held), -EPIPE (not streaming, or
  /// frameLimit frames delivered), -EIO (rendering failed; counted as errored).
  int dequeue(FrameView& frame, int timeoutMs) override;
  /// Returns a frame's buffer; views of another stream or slot are ignored.
  void requeue(const FrameView& frame) override;

  SourceInfo info() const override;
  SourceCounters counters() const override { return counters_; }
  const char* describe() const override { return "sim"; }
  int maxOutstanding() const override { return config_.bufferCount - 1; }

  /// Why start() or dequeue() last failed, or "".
  const char* lastError() const override { return lastError_.data(); }
  const Config& config() const { return config_; }

 private:
  struct Slot {
    std::vector<uint8_t> pixels;
    GroundTruth truth;
    uint64_t sequence = 0;
    bool outstanding = false;
  };

  explicit SimSource(Config config);
  int64_t dueUtime(uint64_t sequence) const;

  Config config_;
  std::unique_ptr<Renderer> renderer_;
  std::vector<Slot> slots_;
  Scene scene_;
  int strideBytes_ = 0;
  bool streaming_ = false;
  uint64_t sequence_ = 0;
  int outstanding_ = 0;
  int64_t startUtime_ = 0;
  uint64_t firstFrame_ = 0;  ///< monotonicTimeBase: the grid index k of sequence 0
  SourceCounters counters_;
  std::array<char, 512> lastError_{};  // fixed so a failing dequeue() need not allocate
};

}  // namespace edgetrack
