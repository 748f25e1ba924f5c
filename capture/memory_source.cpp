// SPDX-License-Identifier: Apache-2.0
// A frame source that replays frames held in memory: for tests, benchmarks and still images.
#include "capture/memory_source.h"

#include <cerrno>
#include <memory>

#include "common/clock.h"

namespace edgetrack {

std::unique_ptr<MemorySource> MemorySource::create(Config config, std::string* error) {
  if (config.images.empty()) {
    if (error) *error = "memory source: no images";
    return nullptr;
  }
  for (std::size_t i = 0; i < config.images.size(); ++i) {
    const Image& im = config.images[i];
    const int bpp = bytesPerPixel(im.format);
    const bool packedOk = bpp == 0 || im.strideBytes >= im.width * bpp;
    const std::size_t need =
        bpp == 0 ? 1
                 : static_cast<std::size_t>(im.strideBytes) * static_cast<std::size_t>(im.height);
    if (im.width <= 0 || im.height <= 0 || !packedOk || im.pixels.size() < need) {
      if (error) *error = "memory source: image " + std::to_string(i) + " has an inconsistent size";
      return nullptr;
    }
  }
  return std::unique_ptr<MemorySource>(new MemorySource(std::move(config)));
}

int MemorySource::start() {
  started_ = true;
  outstanding_ = false;
  next_ = 0;
  return 0;
}

void MemorySource::stop() {
  started_ = false;
  outstanding_ = false;
}

int MemorySource::dequeue(FrameView& frame, int /*timeoutMs*/) {
  if (!started_) return -EPIPE;
  if (outstanding_) return -EBUSY;
  if (next_ >= config_.images.size()) {
    if (!config_.loop) return -EPIPE;
    next_ = 0;
  }
  const Image& im = config_.images[next_];
  frame = FrameView{};
  frame.data = im.pixels.data();
  frame.sizeBytes = im.pixels.size();
  frame.width = im.width;
  frame.height = im.height;
  frame.strideBytes = im.strideBytes;
  frame.format = im.format;
  frame.sequence = sequence_++;
  frame.exposureUtime = monotonicUtime();
  frame.availableUtime = frame.exposureUtime;
  frame.slot = static_cast<uint32_t>(next_);
  frame.truth = im.truth.count > 0 ? &im.truth : nullptr;
  ++next_;
  outstanding_ = true;
  ++counters_.delivered;
  return 0;
}

void MemorySource::requeue(const FrameView& /*frame*/) { outstanding_ = false; }

SourceInfo MemorySource::info() const {
  const Image& im = config_.images.front();
  return SourceInfo{im.width, im.height, im.format, config_.nominalFps};
}

}  // namespace edgetrack
