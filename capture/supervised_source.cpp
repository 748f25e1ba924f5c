// SPDX-License-Identifier: Apache-2.0
// Keeps a camera source streaming across unplugs, stalls and fatal errors, with backoff.
#include "capture/supervised_source.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <spdlog/spdlog.h>

#include "common/clock.h"

namespace edgetrack {
namespace {

// Errors that mean "the camera is not (or no longer) there", worth waiting for.
bool isAbsence(int rc) {
  return rc == -ENODEV || rc == -ENXIO || rc == -ENOENT || rc == -EBUSY || rc == -EIO ||
         rc == -ETIMEDOUT || rc == -EAGAIN;
}

}  // namespace

SupervisedSource::SupervisedSource(std::unique_ptr<FrameSource> inner, SupervisorOptions options)
    : inner_(std::move(inner)), options_(options) {
  backoffUs_ = options_.initialBackoffUs;
}

SourceCounters SupervisedSource::counters() const {
  SourceCounters c = inner_->counters();
  c.supervised = true;
  c.presence = state_;
  c.cameraLosses = losses_;
  c.cameraReopens = reopens_;
  c.openFailures = failedAttempts_;
  c.lastErrno = lastErrno_;
  c.nextAttemptUtime = state_ == State::kStreaming ? 0 : nextAttemptUtime_;
  return c;
}

const char* SupervisedSource::why(int rc) const {
  const char* message = inner_->lastError();
  return message[0] != '\0' ? message : std::strerror(-rc);
}

int SupervisedSource::tryStart(int64_t now) {
  const int rc = inner_->start();
  if (rc == 0) {
    if (state_ != State::kStreaming && (everStreamed_ || failedAttempts_ > 0)) {
      ++reopens_;
      spdlog::info("camera {}: streaming again after {} failed attempt(s)", inner_->describe(),
                   failedAttempts_);
    }
    state_ = State::kStreaming;
    everStreamed_ = true;
    failedAttempts_ = 0;
    backoffUs_ = options_.initialBackoffUs;
    return 0;
  }
  // The first failure is a warning, the rest (every backoff period, for as long as it takes) debug.
  if (failedAttempts_ == 0) {
    spdlog::warn("camera {}: {} (retrying every {} s at most)", inner_->describe(), why(rc),
                 static_cast<double>(options_.maxBackoffUs) / 1e6);
  } else {
    spdlog::debug("camera {}: still unavailable: {}", inner_->describe(), why(rc));
  }
  ++failedAttempts_;
  lastErrno_ = -rc;
  nextAttemptUtime_ = now + backoffUs_;
  backoffUs_ = std::min(backoffUs_ * 2, options_.maxBackoffUs);
  return rc;
}

int SupervisedSource::start() {
  stopped_ = false;
  state_ = State::kWaitingForCamera;
  const int rc = tryStart(monotonicUtime());
  if (rc < 0 && !isAbsence(rc)) return rc;  // a configuration error: say so, do not retry
  return 0;
}

void SupervisedSource::stop() {
  stopped_ = true;
  inner_->stop();
}

void SupervisedSource::lose(int rc, int64_t now) {
  spdlog::warn("camera {}: lost ({}); stopped, reopening", inner_->describe(),
               rc == -ENODEV      ? "device gone"
               : rc == -ETIMEDOUT ? "no frames: stream stalled"
                                  : "fatal streaming error");
  inner_->stop();
  state_ = State::kCameraLost;
  ++losses_;
  lastErrno_ = -rc;
  failedAttempts_ = 0;
  backoffUs_ = options_.initialBackoffUs;
  // A stalled or errored stream is restarted at once; an unplugged device needs a moment.
  nextAttemptUtime_ = rc == -ENODEV ? now + backoffUs_ : now;
}

int SupervisedSource::dequeue(FrameView& frame, int timeoutMs) {
  if (stopped_) return -EPIPE;
  const int64_t now = monotonicUtime();
  if (state_ != State::kStreaming) {
    if (now >= nextAttemptUtime_) {
      if (tryStart(now) == 0) return -EAGAIN;  // frames from the next call on
    }
    // Sleep towards the next attempt, but never past the caller's timeout: it checks signals.
    const int64_t waitUs =
        std::clamp<int64_t>(nextAttemptUtime_ - monotonicUtime(), 0, int64_t{timeoutMs} * 1000);
    if (waitUs > 0) usleep(static_cast<useconds_t>(waitUs));
    return -EAGAIN;
  }
  const int rc = inner_->dequeue(frame, timeoutMs);
  if (rc == -ENODEV || rc == -EIO || rc == -ETIMEDOUT) {
    lose(rc, now);
    return -EAGAIN;
  }
  if (rc < 0) return rc;
  if (haveSequence_ && frame.sequence + sequenceOffset_ <= lastSequence_) {
    sequenceOffset_ = lastSequence_ + 1 - frame.sequence;
  }
  frame.sequence += sequenceOffset_;
  lastSequence_ = frame.sequence;
  haveSequence_ = true;
  return 0;
}

void SupervisedSource::requeue(const FrameView& frame) {
  FrameView inner = frame;
  inner.sequence -= sequenceOffset_;
  inner_->requeue(inner);
}

int64_t SupervisedSource::retryInUs(int64_t nowUtime) const {
  if (state_ == State::kStreaming) return 0;
  return std::max<int64_t>(nextAttemptUtime_ - nowUtime, 0);
}

}  // namespace edgetrack
