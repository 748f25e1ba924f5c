// SPDX-License-Identifier: Apache-2.0
// A frame source that replays frames held in memory: for tests, benchmarks and still images.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "capture/frame_source.h"

namespace edgetrack {

/// Replays a fixed list of images, in order, optionally looping. The images are copied once at
/// construction; dequeue() hands out views of them without copying or allocating.
class MemorySource final : public FrameSource {
 public:
  struct Image {
    std::vector<uint8_t> pixels;  ///< rows of strideBytes bytes
    int width = 0;
    int height = 0;
    int strideBytes = 0;
    PixelFormat format = PixelFormat::kGray8;
    GroundTruth truth;  ///< count = 0 when there is none
  };

  struct Config {
    std::vector<Image> images;
    bool loop = false;      ///< restart at the first image instead of ending with -EPIPE
    double nominalFps = 0;  ///< reported only; frames are handed out as fast as asked for
  };

  /// Fails (nullptr and a message) if there are no images, or an image's size is inconsistent.
  static std::unique_ptr<MemorySource> create(Config config, std::string* error);

  int start() override;
  void stop() override;
  int dequeue(FrameView& frame, int timeoutMs) override;
  void requeue(const FrameView& frame) override;
  SourceInfo info() const override;
  SourceCounters counters() const override { return counters_; }
  const char* describe() const override { return "memory"; }
  int maxOutstanding() const override { return 1; }

 private:
  explicit MemorySource(Config config) : config_(std::move(config)) {}

  Config config_;
  bool started_ = false;
  bool outstanding_ = false;
  std::size_t next_ = 0;
  uint64_t sequence_ = 0;
  SourceCounters counters_;
};

}  // namespace edgetrack
