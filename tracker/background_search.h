// SPDX-License-Identifier: Apache-2.0
// A full search run beside the frame path: one worker thread, a frame copy, a CPU budget.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>

#include <opencv2/core/mat.hpp>

namespace edgetrack {

/// CPU time of the calling thread (CLOCK_THREAD_CPUTIME_ID), microseconds.
int64_t threadCpuUs();

/// Lowers the calling thread below the frame path: SCHED_BATCH, 10 nice levels down (a SCHED_FIFO
/// daemon's threads inherit FIFO, which would let a search preempt frames). Best effort: a
/// thread may always lower itself, and a refusal changes only the scheduling.
void lowerThreadPriority();

/// A token bucket on CPU time, so that full searches use at most `share` of one core, whatever
/// the scene costs them. Tokens are CPU microseconds, earned at `share` per wall microsecond and
/// held up to `share` x kCapacityWindowUs. A search may start only while the bucket holds what
/// the last one cost (or is full, when one costs more than it holds) and is charged what it
/// really cost when it ends, so the bucket can go into debt by one search's overshoot; until the
/// debt is earned back every search is refused. Over any window of T seconds searches use at
/// most share x (T + kCapacityWindowUs) plus one search's CPU. Single-threaded: the frame loop
/// owns it. Times are passed in, so tests drive it with a fake clock.
class CpuBudget {
 public:
  static constexpr int64_t kCapacityWindowUs = 250000;

  /// `share` of one core in (0, 1]; 0 or less: no budget (allows() is always true).
  explicit CpuBudget(double share = 0);

  bool limited() const { return share_ > 0; }
  double share() const { return share_; }
  /// Whether a search may start at `nowUs` (any monotonic clock, microseconds).
  bool allows(int64_t nowUs);
  /// A search that ended at `nowUs` used `cpuUs`.
  void charge(int64_t nowUs, int64_t cpuUs);
  /// Tokens at the last allows() or charge(), CPU microseconds (negative: in debt).
  double tokensUs() const { return tokensUs_; }

 private:
  void refill(int64_t nowUs);

  double share_ = 0;
  double capacityUs_ = 0;
  double tokensUs_ = 0;
  double lastCostUs_ = 0;
  int64_t lastUs_ = 0;
  bool started_ = false;
};

/// One worker thread that runs `Job::run(const cv::Mat&)` on a private copy of a frame, so that
/// the frame loop never waits for it unless it chooses to. The copy's buffer is allocated on the
/// first frame (the camera's size; it changes only if the frame size does) and reused. The job
/// and its result belong to the worker from start() until collect() hands them back.
///
/// The worker's state is shared with its thread, so a search destroyed while its job is still
/// running (libapriltag and OpenCV cannot be interrupted) leaves nothing dangling: the thread is
/// joined when the job ends within 2 s, else detached to finish alone.
///
/// Job: default-constructible; `void run(const cv::Mat& image)` runs on the worker thread.
template <typename Job>
class BackgroundSearch {
 public:
  /// What one finished run reports along with the job.
  struct Outcome {
    uint64_t frameSeq = 0;  ///< the frame start() copied
    int64_t cpuUs = 0;      ///< the worker thread's CPU time for the run (thread CPU clock)
    int64_t wallUs = 0;
  };

  /// `lowPriority`: the worker runs below the frame path (lowerThreadPriority()), for a search
  /// the frame loop never waits for. Off, a caller that waits for it is not held up by it.
  explicit BackgroundSearch(bool lowPriority = false) : shared_(std::make_shared<Shared>()) {
    thread_ = std::thread(&Shared::run, shared_, lowPriority);
  }
  BackgroundSearch(const BackgroundSearch&) = delete;
  BackgroundSearch& operator=(const BackgroundSearch&) = delete;

  ~BackgroundSearch() {
    bool running;
    {
      std::unique_lock lock(shared_->mutex);
      shared_->quit = true;
      shared_->hold = false;
      shared_->wake.notify_all();
      shared_->wake.wait_for(lock, std::chrono::seconds(2),
                             [&] { return shared_->state != kRunning; });
      running = shared_->state == kRunning;
    }
    // A job stuck on a pathological frame must not hold up shutdown: let it end alone.
    if (running) {
      thread_.detach();
    } else if (thread_.joinable()) {
      thread_.join();
    }
  }

  /// The job, to set up before the first start() (its thread-safe configuration).
  Job& job() { return shared_->job; }

  /// Neither queued nor running nor holding an uncollected result.
  bool idle() const {
    std::lock_guard lock(shared_->mutex);
    return shared_->state == kIdle;
  }
  /// Queued or running.
  bool busy() const {
    std::lock_guard lock(shared_->mutex);
    return shared_->state == kQueued || shared_->state == kRunning;
  }

  /// Copies `gray` and queues a run on it; false (nothing copied) unless idle.
  bool start(const cv::Mat& gray, uint64_t frameSeq) {
    Shared& s = *shared_;
    std::lock_guard lock(s.mutex);
    if (s.state != kIdle) return false;
    gray.copyTo(s.image);  // allocates on the first frame only: same size every time
    s.outcome = Outcome{};
    s.outcome.frameSeq = frameSeq;
    s.state = kQueued;
    s.wake.notify_all();
    return true;
  }

  /// If a run has finished, calls `consume(const Job&, const Outcome&)` and becomes idle;
  /// returns whether it did. Never waits.
  template <typename F>
  bool collect(F&& consume) {
    Shared& s = *shared_;
    std::lock_guard lock(s.mutex);
    if (s.state != kDone) return false;
    std::forward<F>(consume)(static_cast<const Job&>(s.job),
                             static_cast<const Outcome&>(s.outcome));
    s.state = kIdle;
    return true;
  }

  /// Waits until the queued or running job ends, or `deadline`; true when it has ended (then
  /// collect() hands it over). For callers that choose to wait (still images).
  bool waitUntil(std::chrono::steady_clock::time_point deadline) {
    std::unique_lock lock(shared_->mutex);
    return shared_->wake.wait_until(lock, deadline, [&] { return finishedLocked(); });
  }
  /// Waits however long the job takes.
  void wait() {
    std::unique_lock lock(shared_->mutex);
    shared_->wake.wait(lock, [&] { return finishedLocked(); });
  }

  /// Tests only: while held, a queued job does not start, so a test can show what a frame does
  /// while a search is outstanding, then release it.
  void hold(bool held) {
    std::lock_guard lock(shared_->mutex);
    shared_->hold = held;
    shared_->wake.notify_all();
  }

 private:
  enum State { kIdle, kQueued, kRunning, kDone };

  struct Shared {
    std::mutex mutex;
    std::condition_variable wake;
    State state = kIdle;
    bool quit = false;
    bool hold = false;
    // The worker's from kQueued to kDone, the frame loop's otherwise.
    Job job;
    cv::Mat image;
    Outcome outcome;

    static void run(std::shared_ptr<Shared> self, bool lowPriority) {
      if (lowPriority) lowerThreadPriority();
      std::unique_lock lock(self->mutex);
      for (;;) {
        self->wake.wait(lock,
                        [&] { return self->quit || (self->state == kQueued && !self->hold); });
        if (self->quit) return;
        self->state = kRunning;
        lock.unlock();
        const auto wall0 = std::chrono::steady_clock::now();
        const int64_t cpu0 = threadCpuUs();
        self->job.run(self->image);
        const int64_t cpu = threadCpuUs() - cpu0;
        const auto wall = std::chrono::steady_clock::now() - wall0;
        lock.lock();
        self->outcome.cpuUs = cpu;
        self->outcome.wallUs = std::chrono::duration_cast<std::chrono::microseconds>(wall).count();
        self->state = kDone;
        self->wake.notify_all();
      }
    }
  };

  bool finishedLocked() const { return shared_->state == kDone || shared_->state == kIdle; }

  std::shared_ptr<Shared> shared_;
  std::thread thread_;
};

}  // namespace edgetrack
