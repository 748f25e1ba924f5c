// SPDX-License-Identifier: Apache-2.0
// The shared libapriltag detector: RAII, filters, one detection per frame on a worker thread.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <utility>

#include <apriltag/apriltag.h>
#include <fmt/format.h>

#include "tracker/apriltag_internal.h"

namespace edgetrack {
namespace {

// How many frames old a late detection may be and still seed a local refinement: a detection
// run beside the frame path (background) arrives frames late, the more so on a fast camera or a
// loaded machine, and the refinement on the later frame (its code checked) is what refuses a
// tag that has moved too far, whatever the age.
constexpr uint64_t kMaxStaleFrames = 30;

using DetectorPtr = std::unique_ptr<apriltag_detector_t, AprilTagDetectorDeleter>;

struct DetectionsDeleter {
  void operator()(zarray_t* z) const { apriltag_detections_destroy(z); }
};

}  // namespace

Eigen::Vector3d tagCorner(int k, double sizeM) {
  const double h = sizeM / 2;
  switch (k & 3) {
    case 0:
      return {-h, h, 0};
    case 1:
      return {h, h, 0};
    case 2:
      return {h, -h, 0};
    default:
      return {-h, -h, 0};
  }
}

const TagDetection* TagDetectionSet::find(int id) const {
  for (int i = 0; i < count; ++i) {
    if (tags[static_cast<std::size_t>(i)].id == id) return &tags[static_cast<std::size_t>(i)];
  }
  return nullptr;
}

std::string AprilTagOptions::validate() const {
  if (tagFamilyIdCount(family) == 0) return "unknown tag family";
  if (!(decimate >= 1) || !std::isfinite(decimate))
    return fmt::format("decimate must be >= 1, got {}", decimate);
  if (!(blurSigma >= 0) || !std::isfinite(blurSigma))
    return fmt::format("blurSigma must be >= 0, got {}", blurSigma);
  if (threads < 1 || threads > 64) return fmt::format("threads must be 1..64, got {}", threads);
  if (!(sharpening >= 0) || !std::isfinite(sharpening))
    return fmt::format("sharpening must be >= 0, got {}", sharpening);
  if (minWhiteBlackDiff < 0 || minWhiteBlackDiff > 255)
    return fmt::format("minWhiteBlackDiff must be 0..255, got {}", minWhiteBlackDiff);
  if (!(minDecisionMargin >= 0) || !std::isfinite(minDecisionMargin))
    return fmt::format("minDecisionMargin must be >= 0, got {}", minDecisionMargin);
  if (maxHamming < 0 || maxHamming > 2)
    return fmt::format("maxHamming must be 0..2 (libapriltag corrects at most 2), got {}",
                       maxHamming);
  if (!(borderMarginPx >= 0) || !std::isfinite(borderMarginPx))
    return fmt::format("borderMarginPx must be >= 0, got {}", borderMarginPx);
  if (!(maxReprojectionErrorPx > 0) || !std::isfinite(maxReprojectionErrorPx))
    return fmt::format("maxReprojectionErrorPx must be > 0, got {}", maxReprojectionErrorPx);
  if (!(ambiguityRatio > 0 && ambiguityRatio <= 1))
    return fmt::format("ambiguityRatio must be in (0, 1], got {}", ambiguityRatio);
  if (!(ambiguityMinAngleDeg >= 0) || !std::isfinite(ambiguityMinAngleDeg))
    return fmt::format("ambiguityMinAngleDeg must be >= 0, got {}", ambiguityMinAngleDeg);
  if (!(detectBudgetMs >= 0) || !std::isfinite(detectBudgetMs))
    return fmt::format("detectBudgetMs must be >= 0, got {}", detectBudgetMs);
  if (!(maxCpuShare >= 0 && maxCpuShare <= 1))
    return fmt::format("maxCpuShare must be in [0, 1] (0: no limit), got {}", maxCpuShare);
  return {};
}

void detectTags(apriltag_detector* td, const AprilTagOptions& options, const cv::Mat& gray,
                TagDetectionSet& out, TagRejections& rejected) {
  out.count = 0;
  if (gray.empty() || gray.type() != CV_8UC1) return;
  // A borrowed view: libapriltag reads the pixels and does not keep them.
  image_u8_t im{gray.cols, gray.rows, static_cast<int32_t>(gray.step[0]), gray.data};
  errno = 0;
  std::unique_ptr<zarray_t, DetectionsDeleter> dets(apriltag_detector_detect(td, &im));
  if (!dets) return;  // out of memory or a thread failure (errno): nothing found this frame
  const int n = zarray_size(dets.get());
  const double w = gray.cols;
  const double h = gray.rows;
  const double m = options.borderMarginPx;
  for (int i = 0; i < n; ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(dets.get(), i, &d);
    if (d == nullptr) continue;
    if (d->hamming > options.maxHamming) {
      ++rejected.hamming;
      continue;
    }
    if (d->decision_margin < options.minDecisionMargin) {
      ++rejected.margin;
      continue;
    }
    TagDetection t;
    t.id = d->id;
    t.hamming = d->hamming;
    t.decisionMargin = d->decision_margin;
    bool nearBorder = false;
    for (int k = 0; k < 4; ++k) {
      // libapriltag's pixel centres are at (0.5, 0.5), OpenCV's at (0, 0). Its corner k is the
      // tag-coordinate corner of tagCorner(k): (-1, 1), (1, 1), (1, -1), (-1, -1).
      t.corners[static_cast<std::size_t>(k)] = {d->p[k][0] - 0.5, d->p[k][1] - 0.5};
      const Eigen::Vector2d& c = t.corners[static_cast<std::size_t>(k)];
      if (!(c.x() >= m && c.y() >= m && c.x() <= w - 1 - m && c.y() <= h - 1 - m))
        nearBorder = true;
    }
    if (nearBorder) {
      ++rejected.border;
      continue;
    }
    if (out.count < kMaxTagDetections) out.tags[static_cast<std::size_t>(out.count++)] = t;
  }
}

void AprilTagDetectorDeleter::operator()(apriltag_detector* td) const {
  apriltag_detector_destroy(td);
}

void TagDetectionJob::run(const cv::Mat& image) {
  rejected = {};
  detectTags(td.get(), options, image, result, rejected);
}

namespace {

int64_t steadyNowUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

AprilTagDetector::Impl::Impl() : nowUs(&steadyNowUs) {}
AprilTagDetector::Impl::~Impl() = default;

std::string AprilTagDetector::Impl::init(const AprilTagOptions& o) {
  options = o;
  std::shared_ptr<TagFamilyHandle> fam = TagFamilyHandle::create(o.family);
  if (!fam) return fmt::format("libapriltag has no family {}", tagFamilyName(o.family));
  if (fam->idCount() != tagFamilyIdCount(o.family))
    return fmt::format("libapriltag's {} has {} ids, expected {}", tagFamilyName(o.family),
                       fam->idCount(), tagFamilyIdCount(o.family));
  DetectorPtr td(apriltag_detector_create());
  if (!td) return "apriltag_detector_create failed";
  // Decoding up to maxHamming bits only: libapriltag's tables for 2 bits of tagStandard41h12
  // are large, and detections beyond maxHamming would be dropped anyway.
  apriltag_detector_add_family_bits(td.get(), fam->get(), o.maxHamming);
  td->quad_decimate = static_cast<float>(o.decimate);
  td->quad_sigma = static_cast<float>(o.blurSigma);
  td->nthreads = o.threads;
  td->refine_edges = o.refineEdges;
  td->decode_sharpening = o.sharpening;
  td->qtp.min_white_black_diff = o.minWhiteBlackDiff;
  const auto ids = static_cast<std::size_t>(fam->idCount());
  registered.assign(ids, 0);
  reported.assign(ids, 0);
  newUnconfigured.reserve(ids);
  family = fam;
  budget = CpuBudget(o.maxCpuShare);
  // Below the frame path only where no frame waits for it: a frame waiting on a starved worker
  // would be held up the longer.
  search = std::make_unique<BackgroundSearch<TagDetectionJob>>(o.background);
  // The job is the worker's only once queued: set up before the first start().
  search->job().options = o;
  search->job().family = fam;
  search->job().td = std::move(td);
  return {};
}

void AprilTagDetector::Impl::registerId(int id) {
  if (id >= 0 && static_cast<std::size_t>(id) < registered.size())
    registered[static_cast<std::size_t>(id)] = 1;
}

void AprilTagDetector::Impl::beginFrame(uint64_t seq) {
  if (seq == frameSeq) return;
  frameSeq = seq;
  queuedThisFrame = false;
  skippedThisFrame = false;
  haveDeadline = false;
  collect();
}

void AprilTagDetector::Impl::collect() {
  search->collect(
      [&](const TagDetectionJob& job, const BackgroundSearch<TagDetectionJob>::Outcome& outcome) {
        current = job.result;
        current.frameSeq = outcome.frameSeq;
        haveCurrent = true;
        // libapriltag's own pool threads (threads > 1) are not on the worker's clock: counted as
        // busy for the whole run, an upper bound.
        const int64_t cpuUs =
            outcome.cpuUs + static_cast<int64_t>(options.threads - 1) * outcome.wallUs;
        budget.charge(nowUs(), cpuUs);
        const TagRejections& rejected = job.rejected;
        std::lock_guard lock(mutex);
        ++counters.fullDetections;
        counters.detectionCpuUs += cpuUs;
        counters.rejectedBorder += static_cast<uint64_t>(rejected.border);
        counters.rejectedMargin += static_cast<uint64_t>(rejected.margin);
        counters.rejectedHamming += static_cast<uint64_t>(rejected.hamming);
        for (int i = 0; i < current.count; ++i) {
          const int id = current.tags[static_cast<std::size_t>(i)].id;
          if (id < 0 || static_cast<std::size_t>(id) >= registered.size()) continue;
          const auto u = static_cast<std::size_t>(id);
          if (registered[u] != 0) {
            ++counters.detections;
            continue;
          }
          ++counters.unconfigured;
          if (reported[u] == 0) {
            reported[u] = 1;
            newUnconfigured.push_back(id);  // capacity is the id count: no allocation
          }
        }
      });
}

DetectionResult AprilTagDetector::Impl::request(const cv::Mat& gray,
                                                std::chrono::steady_clock::time_point deadline,
                                                bool wait, bool start) {
  // One frame, one deadline: a second target asking later does not extend the frame's wait.
  // Callers that do not wait do not shorten it either.
  wait = wait && !options.background;
  if (wait && (!haveDeadline || deadline < frameDeadline)) {
    frameDeadline = deadline;
    haveDeadline = true;
  }
  const bool bounded = options.detectBudgetMs > 0;
  collect();
  for (;;) {
    if (haveCurrent && current.frameSeq == frameSeq) break;  // this frame's: fresh
    if (search->idle()) {
      if (queuedThisFrame || !start) break;  // never detect a frame twice
      if (!budget.allows(nowUs())) {
        if (!skippedThisFrame) {
          skippedThisFrame = true;
          std::lock_guard lock(mutex);
          ++counters.skippedForBudget;
        }
        break;
      }
      search->start(gray, frameSeq);
      queuedThisFrame = true;
    }
    if (!wait) break;
    bool ended = true;
    if (bounded) {
      ended = search->waitUntil(frameDeadline);
    } else {
      search->wait();
    }
    collect();
    if (!ended) break;
  }
  DetectionResult r;
  r.queued = queuedThisFrame;
  if (haveCurrent && current.frameSeq == frameSeq) {
    r.fresh = &current;
  } else {
    r.pending = true;
    if (haveCurrent && current.frameSeq + kMaxStaleFrames >= frameSeq) r.stale = &current;
  }
  return r;
}

AprilTagDetector::AprilTagDetector() : impl_(std::make_unique<Impl>()) {}
AprilTagDetector::~AprilTagDetector() = default;

std::shared_ptr<AprilTagDetector> AprilTagDetector::create(const AprilTagOptions& options,
                                                           std::string* error) {
  std::string e = options.validate();
  std::shared_ptr<AprilTagDetector> d;
  if (e.empty()) {
    d.reset(new AprilTagDetector());
    e = d->impl_->init(options);
  }
  if (!e.empty()) {
    if (error != nullptr) *error = "apriltag detector: " + e;
    return nullptr;
  }
  return d;
}

const AprilTagOptions& AprilTagDetector::options() const { return impl_->options; }

AprilTagCounters AprilTagDetector::counters() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->counters;
}

int AprilTagDetector::takeNewUnconfiguredIds(int* ids, int capacity) {
  std::lock_guard lock(impl_->mutex);
  auto& pending = impl_->newUnconfigured;
  const int n = std::min<int>(capacity, static_cast<int>(pending.size()));
  if (n <= 0) return 0;
  std::copy(pending.begin(), pending.begin() + n, ids);
  pending.erase(pending.begin(), pending.begin() + n);
  return n;
}

AprilTagDetector::Impl& AprilTagDetector::impl() { return *impl_; }

}  // namespace edgetrack
