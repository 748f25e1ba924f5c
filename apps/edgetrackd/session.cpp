// SPDX-License-Identifier: Apache-2.0
// One running configuration of the daemon: source, tracker, LCM bus, publisher and pipeline.
#include "apps/edgetrackd/session.h"

#include <cmath>
#include <cstring>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "apps/common/exit_codes.h"
#include "common/clock.h"
#include "transport/status_names.h"

namespace edgetrack {

std::unique_ptr<Session> Session::start(const DaemonConfig& config,
                                        std::unique_ptr<PipelineParts> parts, std::string* error,
                                        int* exitCode) {
  std::unique_ptr<Session> s(new Session(config));
  s->parts_ = std::move(parts);
  std::string busError;
  s->bus_ = LcmBus::create(config.lcm.url, &busError);
  if (!s->bus_) {
    *error = fmt::format("LCM: {}", busError);
    *exitCode = kExitRuntime;
    return nullptr;
  }
  s->publisher_ = std::make_unique<Publisher>(
      *s->bus_,
      PublisherChannels{config.lcm.poseChannel, config.lcm.statusChannel, config.lcm.truthChannel,
                        config.lcm.worldTruthChannel},
      config.cameraId);
  PipelineOptions options;
  options.cameraId = config.cameraId;
  options.statusPeriodUs = static_cast<int64_t>(config.statusPeriodS * 1e6);
  options.maxReprojectionPx = config.maxReprojectionPx;
  if (config.source == SourceKind::kSim) {
    options.clockOffsetUs = std::llround(config.sim.clockOffsetMs * 1e3);
    options.worldFromCamera = config.sim.worldFromCamera;
  }
  s->pipeline_ =
      std::make_unique<Pipeline>(*s->parts_->source, *s->parts_->tracker, *s->publisher_, options);
  s->pipeline_->setTagDetectors(&s->parts_->tagDetectors);
  if (config.snapshot.enabled) {
    s->snapshotBus_ = LcmBus::create(config.lcm.url, &busError);
    std::string snapshotError;
    if (s->snapshotBus_) {
      s->snapshot_ = SnapshotWorker::create(
          config.snapshot, s->parts_->tracker->camera(), annotationTargets(config), config.cameraId,
          options.clockOffsetUs, *s->snapshotBus_, &snapshotError);
    } else {
      snapshotError = fmt::format("snapshot: LCM: {}", busError);
    }
    if (!s->snapshot_) {
      *error = snapshotError;
      *exitCode = kExitRuntime;
      return nullptr;
    }
    s->pipeline_->setFrameObserver(s->snapshot_.get());
    spdlog::info("snapshot: {}x{} JPEG (quality {}) at most every {} s on {}",
                 s->snapshot_->width(), s->snapshot_->height(), config.snapshot.jpegQuality,
                 config.snapshot.periodS, config.snapshot.channel);
  }

  FrameSource& source = *s->parts_->source;
  if (const int rc = source.start(); rc < 0) {
    *error = fmt::format("source {}: cannot start: {}", source.describe(), std::strerror(-rc));
    *exitCode = kExitRuntime;
    s->pipeline_->setState(lcmt_status::STATE_ERROR);
    s->pipeline_->publishStatusIfDue(monotonicUtime(), true);
    return nullptr;
  }
  s->started_ = true;
  s->lastLineUtime_ = monotonicUtime();
  return s;
}

Session::~Session() {
  if (started_) parts_->source->stop();
}

std::string Session::statusLine(int64_t nowUtime) {
  const SourceCounters c = parts_->source->counters();
  const double seconds = nowUtime > lastLineUtime_ ? (nowUtime - lastLineUtime_) * 1e-6 : 0.0;
  const uint64_t frames = pipeline_->framesProcessed();
  const uint64_t poses = pipeline_->posesPublished();
  const double frameRate = seconds > 0 ? (frames - lastLineFrames_) / seconds : 0.0;
  const double poseRate = seconds > 0 ? (poses - lastLinePoses_) / seconds : 0.0;
  lastLineUtime_ = nowUtime;
  lastLineFrames_ = frames;
  lastLinePoses_ = poses;
  return fmt::format(
      "{}: {:.1f} frames/s, {:.1f} poses/s, {} frames, {} dropped, {} errored ({}, {} "
      "target{}){}{}",
      stateName(pipeline_->state()), frameRate, poseRate, frames, c.dropped, c.errored,
      parts_->source->describe(), config_.targets.size(), config_.targets.size() == 1 ? "" : "s",
      statusNote_.empty() ? "" : "; ", statusNote_);
}

}  // namespace edgetrack
