// SPDX-License-Identifier: Apache-2.0
// Tracker::process on arbitrary GRAY8 frames (tracker_fuzz.h: the first bytes choose the size,
// stride and calibration, the rest is pixels), with one target: a checkerboard
// (EDGETRACK_FUZZ_APRILTAG undefined) or a tag36h11 AprilTag. The search runs in the calling
// thread (no budget), so every input gives the same result. One tracker per frame size is kept
// (a few sizes at a time), reset before every input.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "fuzz/fuzz_check.h"
#include "fuzz/tracker_fuzz.h"
#include "tracker/tracker.h"
#ifdef EDGETRACK_FUZZ_APRILTAG
#include "tracker/apriltag.h"
#else
#include "tracker/checkerboard_tracker.h"
#endif

using namespace edgetrack;
using fuzz::check;

namespace {

std::unique_ptr<Tracker> makeTracker(int width, int height) {
  const CameraModel camera = CameraModel::fromVerticalFov(width, height, 60.0);
  std::string error;
  std::vector<std::unique_ptr<TargetTracker>> targets;
#ifdef EDGETRACK_FUZZ_APRILTAG
  AprilTagOptions options;
  options.decimate = 1.0;  // small frames: detect at full size
  auto detector = AprilTagDetector::create(options, &error);
  check(detector != nullptr, "AprilTagDetector::create", error);
  targets.push_back(makeAprilTagTracker(1, detector, 0, 0.05, &error));
#else
  const auto board = BoardSpec::parse("5x4:0.01", &error);
  check(board.has_value(), "BoardSpec::parse", error);
  targets.push_back(CheckerboardTracker::create(1, *board, CheckerboardOptions{}, &error));
#endif
  check(targets.back() != nullptr, "target tracker", error);
  auto tracker = Tracker::create(camera, std::move(targets), &error);
  // A camera too small for its target is refused at creation: not a frame-path finding.
  return tracker;
}

Tracker* trackerFor(int width, int height) {
  static std::map<std::pair<int, int>, std::unique_ptr<Tracker>> trackers;
  const auto key = std::make_pair(width, height);
  auto it = trackers.find(key);
  if (it == trackers.end()) {
    if (trackers.size() >= 8) trackers.clear();
    it = trackers.emplace(key, makeTracker(width, height)).first;
  }
  return it->second.get();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size < fuzz::kFrameHeaderBytes) return 0;
  const int width = 1 + ((data[0] | data[1] << 8) % fuzz::kMaxFrameSide);
  const int height = 1 + ((data[2] | data[3] << 8) % fuzz::kMaxFrameSide);
  const int stride = width + data[4] % 64;
  const uint8_t flags = data[5];
  const uint8_t* pixels = data + fuzz::kFrameHeaderBytes;
  const std::size_t pixelBytes = size - fuzz::kFrameHeaderBytes;

  const std::size_t full = static_cast<std::size_t>(stride) * height;
  const std::size_t frameBytes = (flags & fuzz::kTruncated) ? std::min(pixelBytes, full) : full;
  // An exact-size heap block: a read past the frame's end is caught.
  std::vector<uint8_t> frame(frameBytes);
  for (std::size_t i = 0; i < frameBytes && pixelBytes > 0; ++i) frame[i] = pixels[i % pixelBytes];

  Tracker* tracker = trackerFor(width + ((flags & fuzz::kCameraMismatch) ? 1 : 0), height);
  if (tracker == nullptr) return 0;
  tracker->reset();
  FrameView view;
  view.data = frame.empty() ? nullptr : frame.data();
  view.sizeBytes = frame.size();
  view.width = width;
  view.height = height;
  view.strideBytes = stride;
  view.format = PixelFormat::kGray8;
  TrackResult result;
  for (int pass = 0; pass < ((flags & fuzz::kTwice) ? 2 : 1); ++pass) {
    view.sequence = static_cast<uint64_t>(pass);
    const int rc = tracker->process(view, result);
    check(rc == 0 || rc == -EINVAL || rc == -EDOM, "Tracker::process: unexpected result");
    check(result.count == 1, "Tracker::process: wrong target count");
    // The last row needs only its pixels, not its padding.
    const bool shortFrame = frameBytes < full - static_cast<std::size_t>(stride - width);
    if (shortFrame) check(rc == -EINVAL, "a truncated frame was not refused");
    if (!shortFrame && (flags & fuzz::kCameraMismatch)) {
      check(rc == -EDOM, "a calibration mismatch was not refused");
    }
    const TargetObservation& o = result.targets[0];
    if (rc != 0) check(!o.found, "a refused frame gave a pose");
    if (o.found) {
      check(std::isfinite(o.reprojectionErrorPx) && o.reprojectionErrorPx >= 0,
            "a pose with a bad reprojection error");
      check(o.pose.positionM.allFinite(), "a pose with a non-finite position");
    }
  }
  return 0;
}
