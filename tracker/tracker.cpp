// SPDX-License-Identifier: Apache-2.0
// Runs every configured target's detector on each frame and collects the observations.
#include "tracker/tracker.h"

#include <cerrno>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace edgetrack {

std::unique_ptr<Tracker> Tracker::create(const CameraModel& camera,
                                         std::vector<std::unique_ptr<TargetTracker>> targets,
                                         std::string* error) {
  const auto fail = [&](std::string message) -> std::unique_ptr<Tracker> {
    if (error != nullptr) *error = std::move(message);
    return nullptr;
  };
  if (auto e = camera.validate(); !e.empty()) return fail("tracker: camera: " + e);
  if (targets.empty()) return fail("tracker: no targets configured");
  if (targets.size() > kMaxTargets)
    return fail(fmt::format("tracker: {} targets configured, at most {} supported", targets.size(),
                            kMaxTargets));
  for (std::size_t i = 0; i < targets.size(); ++i) {
    if (!targets[i]) return fail(fmt::format("tracker: target {} is null", i));
    for (std::size_t j = 0; j < i; ++j) {
      if (targets[j]->id() == targets[i]->id())
        return fail(fmt::format("tracker: target id {} configured twice", targets[i]->id()));
    }
  }
  return std::unique_ptr<Tracker>(new Tracker(camera, std::move(targets)));
}

Tracker::Tracker(const CameraModel& camera, std::vector<std::unique_ptr<TargetTracker>> targets)
    : camera_(camera), targets_(std::move(targets)), luma_(camera.height, camera.width, CV_8UC1) {}

void Tracker::reset() {
  for (auto& t : targets_) t->reset();
}

void Tracker::fillNotFound(TrackResult& out, uint32_t flags) const {
  out.count = static_cast<uint32_t>(targets_.size());
  for (std::size_t i = 0; i < targets_.size(); ++i) {
    TargetObservation& o = out.targets[i];
    o = TargetObservation{};
    o.targetId = targets_[i]->id();
    o.kind = targets_[i]->kind();
    o.flags = flags;
  }
}

int Tracker::process(const FrameView& frame, TrackResult& out) {
  if (frame.format == PixelFormat::kMjpeg) {
    fillNotFound(out, 0);
    return -ENOTSUP;
  }
  const int bpp = bytesPerPixel(frame.format);
  // Checked in 64 bits: a corrupt view must not overflow into a "valid" size.
  const int64_t rowBytes = static_cast<int64_t>(frame.width) * bpp;
  if (!frame.valid() || bpp == 0 || frame.strideBytes < rowBytes ||
      static_cast<int64_t>(frame.strideBytes) * (frame.height - 1) + rowBytes >
          static_cast<int64_t>(frame.sizeBytes) ||
      (frame.format == PixelFormat::kYuyv && frame.width % 2 != 0)) {
    fillNotFound(out, 0);
    return -EINVAL;
  }
  if (frame.width != camera_.width || frame.height != camera_.height) {
    fillNotFound(out, obsflags::kCalibrationMismatch);
    return -EDOM;
  }

  // The source's pixels stay read-only; the const_cast only satisfies cv::Mat's constructor.
  auto* pixels = const_cast<uint8_t*>(frame.data);
  const auto stride = static_cast<std::size_t>(frame.strideBytes);
  cv::Mat gray;
  try {
    switch (frame.format) {
      case PixelFormat::kGray8:
        gray = cv::Mat(frame.height, frame.width, CV_8UC1, pixels, stride);
        break;
      case PixelFormat::kRgb8:
        // luma_ already has the camera's size and type, so cvtColor writes into it in place.
        cv::cvtColor(cv::Mat(frame.height, frame.width, CV_8UC3, pixels, stride), luma_,
                     cv::COLOR_RGB2GRAY);
        gray = luma_;
        break;
      case PixelFormat::kYuyv:
        cv::cvtColor(cv::Mat(frame.height, frame.width, CV_8UC2, pixels, stride), luma_,
                     cv::COLOR_YUV2GRAY_YUYV);
        gray = luma_;
        break;
      case PixelFormat::kMjpeg:
        break;
    }
  } catch (const cv::Exception&) {
    fillNotFound(out, 0);
    return -EINVAL;
  }

  out.count = static_cast<uint32_t>(targets_.size());
  ++frameSeq_;
  for (auto& t : targets_) t->beginFrame(frameSeq_);
  for (std::size_t i = 0; i < targets_.size(); ++i) {
    targets_[i]->process(gray, camera_, out.targets[i]);
  }
  return 0;
}

}  // namespace edgetrack
