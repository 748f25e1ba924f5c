// SPDX-License-Identifier: Apache-2.0
// The daemon's low-rate annotated snapshot: a frame copied off the frame path, drawn on, JPEG
// encoded and published as lcmt_snapshot by a worker thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <semaphore>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "apps/common/annotate.h"
#include "apps/common/config.h"
#include "common/camera_model.h"
#include "edgetrack/lcmt_snapshot.hpp"
#include "pipeline/pipeline.h"
#include "transport/message_bus.h"

namespace edgetrack {

struct SnapshotCounters {
  uint64_t published = 0;      ///< snapshots sent
  uint64_t skippedBusy = 0;    ///< periods skipped because the worker was still busy
  uint64_t skippedFormat = 0;  ///< periods skipped: a compressed frame or a size not the camera's
  uint64_t failures = 0;       ///< JPEG encoding or publishing failed
};

/// A FrameObserver for the pipeline. onFrame (the frame loop) does at most once a period a copy
/// of the frame's luma, downscaled to the snapshot's size by nearest-neighbour sampling through
/// index tables built at creation, and of its TrackResult, into buffers sized at creation, then
/// wakes the worker; it never waits, and never allocates. When the worker has not finished the
/// previous one the period is skipped and counted. The worker draws the observations
/// (annotateImage: OpenCV's drawing allocates, on this thread only), encodes with libturbojpeg
/// into a buffer of tjBufSize bytes (TJFLAG_NOREALLOC) and publishes on `bus` from its own
/// thread: `bus` must be safe to publish on from another thread than the frame loop's (the
/// daemon gives it an LcmBus of its own).
class SnapshotWorker final : public FrameObserver {
 public:
  /// @p bus is borrowed and must outlive the worker. Returns nullptr with *error set when the
  /// JPEG encoder cannot be created.
  static std::unique_ptr<SnapshotWorker> create(const SnapshotConfig& config,
                                                const CameraModel& camera,
                                                std::vector<AnnotationTarget> targets,
                                                int32_t cameraId, int64_t clockOffsetUs,
                                                MessageBus& bus, std::string* error);
  ~SnapshotWorker() override;
  SnapshotWorker(const SnapshotWorker&) = delete;
  SnapshotWorker& operator=(const SnapshotWorker&) = delete;

  void onFrame(const FrameView& frame, const TrackResult& result) override;

  /// Safe from any thread.
  SnapshotCounters counters() const;
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  SnapshotWorker(const SnapshotConfig& config, const CameraModel& camera,
                 std::vector<AnnotationTarget> targets, MessageBus& bus);
  void run();
  void encodeAndPublish();

  SnapshotConfig config_;
  CameraModel camera_;
  std::vector<AnnotationTarget> targets_;
  MessageBus& bus_;
  int64_t clockOffsetUs_ = 0;
  int width_ = 0;
  int height_ = 0;
  int64_t periodUs_ = 0;
  int64_t nextDueUtime_ = 0;  // frame loop only
  std::vector<int> sourceX_;  // column of the frame for each snapshot column
  std::vector<int> sourceY_;  // row of the frame for each snapshot row

  // Written by the frame loop while busy_ is false, read by the worker while it is true.
  cv::Mat gray_;
  TrackResult result_;
  int64_t exposureUtime_ = 0;
  uint64_t sequence_ = 0;

  // The worker's own.
  cv::Mat bgr_;
  void* jpegEncoder_ = nullptr;   // tjhandle
  lcmt_snapshot message_{};       // jpeg sized to tjBufSize once; jpeg_size says how much is used
  std::vector<uint8_t> encoded_;  // the largest encoded message, sized once

  std::atomic<bool> busy_{false};
  std::atomic<bool> stop_{false};
  std::counting_semaphore<2> wake_{0};  // a frame, and the destructor's stop, may both be pending
  std::atomic<uint64_t> published_{0}, skippedBusy_{0}, skippedFormat_{0}, failures_{0};
  std::thread thread_;
};

}  // namespace edgetrack
