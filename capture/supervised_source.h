// SPDX-License-Identifier: Apache-2.0
// Keeps a camera source streaming across unplugs, stalls and fatal errors, with backoff.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "capture/frame_source.h"

namespace edgetrack {

struct SupervisorOptions {
  int64_t initialBackoffUs = 250'000;  ///< first wait before reopening a lost camera
  int64_t maxBackoffUs = 5'000'000;    ///< the wait doubles up to this
};

/// A FrameSource that wraps a camera source (V4L2, libcamera) and hides its comings and goings
/// from the frame loop: when the camera is absent or lost, dequeue() returns -EAGAIN (after
/// waiting, so the loop does not spin) and reopens it with exponential backoff. Nothing is
/// delivered while it is away, so no pose can be computed from a stale frame. state() says what
/// the status channel should report.
///
/// Lost means: the source returned -ENODEV (unplugged), -EIO (fatal streaming error) or
/// -ETIMEDOUT (stalled); it is stopped and started again. A start that fails on the very first
/// try for another reason than absence (wrong format, unknown control: a configuration error)
/// is returned by start(), so the daemon exits with the message; after the camera has streamed
/// once, every failure is retried.
class SupervisedSource final : public FrameSource {
 public:
  using State = CameraPresence;

  explicit SupervisedSource(std::unique_ptr<FrameSource> inner, SupervisorOptions options = {});

  int start() override;
  void stop() override;
  int dequeue(FrameView& frame, int timeoutMs) override;
  void requeue(const FrameView& frame) override;
  SourceInfo info() const override { return inner_->info(); }
  /// The inner source's frame counters, with the camera's presence, losses and reopens.
  SourceCounters counters() const override;
  const char* describe() const override { return inner_->describe(); }
  const char* lastError() const override { return inner_->lastError(); }
  int maxOutstanding() const override { return inner_->maxOutstanding(); }

  State state() const { return state_; }
  uint64_t losses() const { return losses_; }    ///< times the camera was lost
  uint64_t reopens() const { return reopens_; }  ///< successful starts after a loss or absence
  /// Failed starts since the camera last streamed (0 while it streams).
  int openFailures() const { return failedAttempts_; }
  /// Positive errno of the last loss or failed start (ENODEV, EIO, ETIMEDOUT, ...); 0 if none yet.
  /// Kept after the camera is back, so the cause of the last loss stays visible.
  int lastErrno() const { return lastErrno_; }
  /// Microseconds from `nowUtime` to the next attempt to open the camera; 0 while it streams or
  /// when the attempt is due.
  int64_t retryInUs(int64_t nowUtime) const;
  int64_t currentBackoffUs() const { return backoffUs_; }
  FrameSource& inner() { return *inner_; }

 private:
  void lose(int rc, int64_t now);
  /// The inner source's message for a failure, or strerror of `rc` when it keeps none.
  const char* why(int rc) const;
  int tryStart(int64_t now);

  std::unique_ptr<FrameSource> inner_;
  SupervisorOptions options_;
  State state_ = State::kWaitingForCamera;
  bool everStreamed_ = false;
  bool stopped_ = true;
  int64_t backoffUs_ = 0;
  int64_t nextAttemptUtime_ = 0;
  uint64_t losses_ = 0;
  uint64_t reopens_ = 0;
  int failedAttempts_ = 0;
  int lastErrno_ = 0;
  // Sequence numbers handed out keep increasing across reopens of sources that restart theirs.
  uint64_t sequenceOffset_ = 0;
  uint64_t lastSequence_ = 0;
  bool haveSequence_ = false;
};

}  // namespace edgetrack
