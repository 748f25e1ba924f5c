// SPDX-License-Identifier: Apache-2.0
// One running configuration of the daemon: source, tracker, LCM bus, publisher and pipeline.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "apps/common/config.h"
#include "apps/common/setup.h"
#include "apps/common/snapshot_worker.h"
#include "pipeline/pipeline.h"
#include "transport/lcm_bus.h"
#include "transport/publisher.h"

namespace edgetrack {

/// Everything one configuration builds, started. A reload builds a new Session and drops the old
/// one; members are declared in dependency order so the pipeline goes before what it borrows.
/// The destructor publishes nothing and stops the source.
class Session {
 public:
  /// Creates the bus, the publisher and the pipeline around @p parts (from buildPipelineParts)
  /// and starts the source. On failure returns nullptr, sets *error and *exitCode (kExitConfig for
  /// what a configuration got wrong, kExitRuntime for LCM or the camera), and, when the pipeline
  /// existed, publishes a final status with state ERROR.
  static std::unique_ptr<Session> start(const DaemonConfig& config,
                                        std::unique_ptr<PipelineParts> parts, std::string* error,
                                        int* exitCode);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  const DaemonConfig& config() const { return config_; }
  Pipeline& pipeline() { return *pipeline_; }
  FrameSource& source() { return *parts_->source; }
  /// The AprilTag detectors of this configuration (one per family in use; empty without tags).
  const std::vector<std::shared_ptr<AprilTagDetector>>& tagDetectors() const {
    return parts_->tagDetectors;
  }

  /// The one-line STATUS= text for systemd, e.g. "RUNNING: 30.0 frames/s, 30.0 poses/s, 0
  /// dropped, 0 errored (sim, 1 target)". Rates cover the time since the previous call.
  std::string statusLine(int64_t nowUtime);
  /// Appended to every statusLine() of this session (e.g. that the last reload was refused), so
  /// the periodic STATUS= updates do not hide it; empty: nothing.
  void setStatusNote(std::string note) { statusNote_ = std::move(note); }

 private:
  explicit Session(const DaemonConfig& config) : config_(config) {}

  DaemonConfig config_;
  std::unique_ptr<PipelineParts> parts_;
  std::unique_ptr<LcmBus> bus_;
  std::unique_ptr<Publisher> publisher_;
  // [snapshot]: its own LCM instance, published on from the worker's thread only.
  std::unique_ptr<LcmBus> snapshotBus_;
  std::unique_ptr<SnapshotWorker> snapshot_;
  std::unique_ptr<Pipeline> pipeline_;
  bool started_ = false;
  int64_t lastLineUtime_ = 0;
  uint64_t lastLineFrames_ = 0;
  uint64_t lastLinePoses_ = 0;
  std::string statusNote_;
};

}  // namespace edgetrack
