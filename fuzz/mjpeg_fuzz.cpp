// SPDX-License-Identifier: Apache-2.0
// The V4L2 source's Motion-JPEG decoder on arbitrary bytes. The first 6 bytes choose the
// destination's width, height (1..512 each) and row padding (0..255 bytes); the rest is the
// frame. The destination is an exact-size heap block, so a write past it is caught.
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "capture/mjpeg_decoder.h"
#include "fuzz/fuzz_check.h"

using edgetrack::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  static std::unique_ptr<edgetrack::MjpegDecoder> decoder = [] {
    std::string error;
    auto d = edgetrack::MjpegDecoder::create(&error);
    check(d != nullptr, "MjpegDecoder::create failed", error);
    return d;
  }();
  if (size < 6) return 0;
  const int width = 1 + ((data[0] | data[1] << 8) % 512);
  const int height = 1 + ((data[2] | data[3] << 8) % 512);
  const int stride = width + data[4];
  const bool usePeekedSize = (data[5] & 1) != 0;
  // Copied so that the frame ends exactly where its heap block does.
  const std::vector<uint8_t> jpeg(data + 6, data + size);

  int peekedW = 0, peekedH = 0;
  const int peek = decoder->peekSize(jpeg.data(), jpeg.size(), &peekedW, &peekedH);
  check(peek == 0 || peek == -EBADMSG, "peekSize: unexpected result");
  int w = width, h = height, s = stride;
  if (usePeekedSize && peek == 0) {
    check(peekedW > 0 && peekedH > 0, "peekSize: non-positive size");
    // Bounded so that a header claiming 65535x65535 costs no gigabytes.
    if (static_cast<int64_t>(peekedW) * peekedH > 1 << 20) return 0;
    w = peekedW;
    h = peekedH;
    s = peekedW + data[4];
  }
  std::vector<uint8_t> out(static_cast<std::size_t>(s) * h);
  const int rc = decoder->decodeToGray(jpeg.data(), jpeg.size(), out.data(), w, h, s);
  check(rc == 0 || rc == -EINVAL || rc == -EBADMSG, "decodeToGray: unexpected result");
  // Inconsistent arguments must be refused, not trusted.
  check(decoder->decodeToGray(jpeg.data(), jpeg.size(), out.data(), w, h, w - 1) == -EINVAL,
        "decodeToGray accepted a stride below the width");
  return 0;
}
