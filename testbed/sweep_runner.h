// SPDX-License-Identifier: Apache-2.0
// Renders and solves a preset's samples, in parallel worker processes with a timeout per sample.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/camera_model.h"
#include "sim_source/renderer.h"
#include "sim_source/sensor_model.h"
#include "sim_source/tagged_object.h"
#include "testbed/preset.h"
#include "tracker/apriltag.h"
#include "tracker/checkerboard_tracker.h"
#include "tracker/target_tracker.h"

namespace edgetrack::testbed {

enum class SampleStatus : int32_t {
  kFound = 0,
  kNotFound = 1,
  kTimeout = 2,  ///< still solving after Preset::solveTimeoutS: killed, counted as not found
  kError = 3,    ///< rendering failed or the worker died
};
const char* sampleStatusName(SampleStatus status);

/// What one sample gave. Plain data: it crosses a pipe from the worker process.
struct SampleResult {
  uint32_t index = 0;
  SampleStatus status = SampleStatus::kError;
  double positionM[3] = {0, 0, 0};
  double orientationWxyz[4] = {1, 0, 0, 0};
  double reprojectionPx = 0;
  uint32_t corners = 0;
  uint32_t flags = 0;  ///< obsflags
  double renderMs = 0;
  double effectsMs = 0;  ///< SensorModel
  double solveMs = 0;    ///< the tracker, wall clock
  /// The tracker, CPU time of the worker's thread (the test bed's tracker runs on the caller's
  /// thread: no search budget, so no search worker).
  double solveCpuMs = 0;
  /// Tags and cubes: TargetObservation::ambiguity and the tags whose corners were used.
  double ambiguity = 0;
  uint32_t tagCount = 0;
  /// The covariance published with the pose (TargetObservation::covariance), if any.
  bool covarianceValid = false;
  double covariance[36] = {};
  /// Boards: the Cramer-Rao bound on the position of the board's origin from this frame's pixels
  /// (boardPoseBound(), m^2, row-major 3 x 3), whether or not the board was found.
  bool boundValid = false;
  double positionBound[9] = {};
  /// kEmpty frames: posed detections (what a daemon configured for every id would publish) and
  /// libapriltag's accepted detections, per Preset::falseFamilies entry.
  uint32_t falsePosed[4] = {0, 0, 0, 0};
  uint32_t falseRaw[4] = {0, 0, 0, 0};
  /// kEmpty frames: boards found by Preset::falseBoard's tracker (0 or 1).
  uint32_t falseBoards = 0;
};

/// Renders a sample (pose, background, light, distortion, sensor) and solves it with the
/// preset's tracker (CheckerboardTracker, an AprilTag tracker or a tag-bundle tracker; for
/// kEmpty frames one AprilTag tracker per id of each false family), in the calling thread, which
/// owns the renderer's EGL context. The tracker is reset before a sample unless the preset is a
/// sequence and the sample continues its lane.
class SampleWorker {
 public:
  static std::unique_ptr<SampleWorker> create(const Preset& preset, std::string* error);
  /// Renders `sample` into image() (camera-sized, GRAY8, stride = width).
  int render(const Sample& sample);
  /// Renders and solves.
  SampleResult run(const Sample& sample);
  const std::vector<uint8_t>& image() const { return image_; }
  const CameraModel& camera() const { return camera_; }
  const BoardSpec& board() const { return board_; }
  /// The scene as last rendered (the pattern, the light).
  const Scene& scene() const { return scene_; }
  /// Boards: the last render's noise-free grey levels and noise variances
  /// (SensorModel::expected()), camera-sized, rows packed.
  const std::vector<float>& expectedImage() const { return expected_; }
  const std::vector<double>& varianceImage() const { return variance_; }
  const char* lastError() const { return renderer_->lastError(); }

 private:
  SampleWorker() = default;
  Preset preset_;
  CameraModel camera_;
  BoardSpec board_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<TargetTracker> tracker_;
  struct FalseFamily {
    std::shared_ptr<AprilTagDetector> detector;
    std::vector<std::unique_ptr<TargetTracker>> trackers;  // one per id of the family
  };
  std::vector<FalseFamily> falseFamilies_;
  std::unique_ptr<TargetTracker> falseBoard_;
  uint64_t frameSeq_ = 0;
  SensorModel sensor_;
  TagLayout cubeLayout_;
  Scene scene_;
  std::vector<uint8_t> image_;
  // Boards: the frame's noise-free grey levels and noise variances, for the bound.
  std::vector<float> expected_;
  std::vector<double> variance_;
  double lastRenderMs_ = 0;
  double lastEffectsMs_ = 0;
};

struct RunOptions {
  int jobs = 2;  ///< worker processes, each with its own EGL context and tracker
  /// Called after every finished sample with (done, total); on the calling thread.
  std::function<void(std::size_t, std::size_t)> progress;
};

/// Runs every sample and fills results[i] for samples[i]. The samples of one lane
/// (Sample::lane) go to one worker, in order. Each worker is a fork()ed process
/// (this process must not have made an EGL context or other threads yet): a sample still solving
/// after preset.solveTimeoutS gets its worker killed and a fresh one started, and is recorded as
/// kTimeout, because OpenCV's full checkerboard search cannot be interrupted and can take minutes
/// on single noisy frames. Returns 0, or -1 with *error when no worker can start.
int runSweep(const Preset& preset, const std::vector<Sample>& samples, const RunOptions& options,
             std::vector<SampleResult>& results, std::string* error);

}  // namespace edgetrack::testbed
