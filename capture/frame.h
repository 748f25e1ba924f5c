// SPDX-License-Identifier: Apache-2.0
// The borrowed view of one camera frame that every source hands to the tracker.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "common/pose.h"

namespace edgetrack {

enum class PixelFormat : uint8_t {
  kGray8,  ///< one byte per pixel, luma
  kRgb8,   ///< three bytes per pixel, R G B
  kYuyv,   ///< 4:2:2 packed, Y0 U Y1 V
  kMjpeg,  ///< one JPEG image per frame; sizeBytes is the compressed size
};

const char* pixelFormatName(PixelFormat format);
/// Bytes per pixel of packed formats, 0 for compressed ones.
int bytesPerPixel(PixelFormat format);

/// Most targets a frame's ground truth (and a track result) can name. Fixed so that frames and
/// results are plain storage that never allocates.
inline constexpr std::size_t kMaxTargets = 16;

/// Where a synthetic source put each target when it rendered the frame.
struct TruthPose {
  uint16_t targetId = 0;
  Pose pose;  ///< target frame -> camera frame
};

struct GroundTruth {
  uint32_t count = 0;
  std::array<TruthPose, kMaxTargets> targets{};

  const TruthPose* find(uint16_t targetId) const {
    for (uint32_t i = 0; i < count; ++i) {
      if (targets[i].targetId == targetId) return &targets[i];
    }
    return nullptr;
  }
};

/// A non-owning view of one frame. The pixels belong to the source (a V4L2 mmap buffer, a
/// libcamera request, a synthetic render target) and stay valid until the view is handed back
/// with FrameSource::requeue(). Copying the view copies no pixels.
struct FrameView {
  const uint8_t* data = nullptr;
  std::size_t sizeBytes = 0;  ///< bytes valid at data (the compressed size for kMjpeg)
  int width = 0;              ///< pixels
  int height = 0;             ///< pixels
  int strideBytes = 0;        ///< bytes from one row to the next
  PixelFormat format = PixelFormat::kGray8;
  uint64_t sequence = 0;       ///< source's frame counter; gaps mean dropped frames
  int64_t exposureUtime = 0;   ///< microseconds, CLOCK_MONOTONIC, start of exposure
  int64_t availableUtime = 0;  ///< microseconds, CLOCK_MONOTONIC, when the source had it ready
  uint32_t slot = 0;           ///< source-private buffer index, for requeue
  const GroundTruth* truth = nullptr;  ///< synthetic sources only; owned by the source like data

  bool valid() const { return data != nullptr && width > 0 && height > 0; }
};

}  // namespace edgetrack
