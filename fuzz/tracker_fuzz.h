// SPDX-License-Identifier: Apache-2.0
// The frame layout of the tracker fuzz targets' inputs, shared with the seed generator.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace edgetrack::fuzz {

/// An input is a 6-byte header, then pixels:
///   bytes 0-1  width - 1 (little-endian, modulo kMaxFrameSide)
///   bytes 2-3  height - 1 (likewise)
///   byte  4    row padding: stride = width + byte 4 % 64
///   byte  5    bit 0: the camera is one pixel wider than the frame (a calibration mismatch)
///              bit 1: the frame holds only the bytes the input has, not stride x height
///              bit 2: the frame is processed a second time (tracking mode if it was found)
/// The pixels fill stride x height bytes row by row, repeating the input's bytes when it has fewer
/// (no pixel bytes: all zero).
inline constexpr int kMaxFrameSide = 320;
inline constexpr std::size_t kFrameHeaderBytes = 6;
inline constexpr uint8_t kCameraMismatch = 1, kTruncated = 2, kTwice = 4;

/// The header of a width x height frame with `flags` and no padding, then its pixels.
inline std::vector<uint8_t> frameInput(int width, int height, uint8_t flags,
                                       const uint8_t* pixels) {
  std::vector<uint8_t> in{static_cast<uint8_t>((width - 1) & 0xff),
                          static_cast<uint8_t>((width - 1) >> 8),
                          static_cast<uint8_t>((height - 1) & 0xff),
                          static_cast<uint8_t>((height - 1) >> 8),
                          0,
                          flags};
  in.insert(in.end(), pixels, pixels + static_cast<std::size_t>(width) * height);
  return in;
}

}  // namespace edgetrack::fuzz
