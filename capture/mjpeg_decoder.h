// SPDX-License-Identifier: Apache-2.0
// Decodes one Motion-JPEG frame straight to 8-bit gray, into memory the caller preallocated.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace edgetrack {

/// A libturbojpeg decompressor made once and reused for every frame. decodeToGray() writes only
/// into the caller's buffer and allocates nothing of its own (libjpeg-turbo's working memory is
/// set up by the handle; see the note in mjpeg_decoder.cpp).
class MjpegDecoder {
 public:
  static std::unique_ptr<MjpegDecoder> create(std::string* error);
  ~MjpegDecoder();
  MjpegDecoder(const MjpegDecoder&) = delete;
  MjpegDecoder& operator=(const MjpegDecoder&) = delete;

  /// Decodes `jpeg` (sizeBytes bytes; the caller still owns it) to gray into `out`, which holds
  /// height rows of strideBytes bytes. The JPEG must be exactly width x height.
  /// Returns 0; -EINVAL when the image has another size (or the arguments are inconsistent);
  /// -EBADMSG when the data is not a complete, valid JPEG (corrupt or truncated: libjpeg's
  /// warnings count as failures, so a half-decoded frame is never passed on).
  int decodeToGray(const uint8_t* jpeg, std::size_t sizeBytes, uint8_t* out, int width, int height,
                   int strideBytes);

  /// Reads the size from the JPEG header without decoding. Returns 0 or -EBADMSG.
  int peekSize(const uint8_t* jpeg, std::size_t sizeBytes, int* width, int* height);

 private:
  explicit MjpegDecoder(void* handle) : handle_(handle) {}
  void* handle_;  ///< tjhandle
};

}  // namespace edgetrack
