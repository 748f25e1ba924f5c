// SPDX-License-Identifier: Apache-2.0
// Decodes one Motion-JPEG frame straight to 8-bit gray, into memory the caller preallocated.
#include "capture/mjpeg_decoder.h"

#include <turbojpeg.h>

#include <cerrno>
#include <climits>

namespace edgetrack {

// libjpeg-turbo asks its memory manager for per-image working memory inside every decompress
// call (a few small blocks, sized by the image width). That is the library's allocation, not
// ours, and it does not grow with the number of frames; the pixels go straight into `out`.

std::unique_ptr<MjpegDecoder> MjpegDecoder::create(std::string* error) {
  tjhandle h = tjInitDecompress();
  if (h == nullptr) {
    if (error)
      *error =
          std::string("libturbojpeg: cannot create a decompressor: ") + tjGetErrorStr2(nullptr);
    return nullptr;
  }
  return std::unique_ptr<MjpegDecoder>(new MjpegDecoder(h));
}

MjpegDecoder::~MjpegDecoder() { tjDestroy(static_cast<tjhandle>(handle_)); }

int MjpegDecoder::peekSize(const uint8_t* jpeg, std::size_t sizeBytes, int* width, int* height) {
  if (jpeg == nullptr || sizeBytes < 4 || sizeBytes > ULONG_MAX) return -EBADMSG;
  int subsamp = 0, colorspace = 0;
  if (tjDecompressHeader3(static_cast<tjhandle>(handle_), jpeg,
                          static_cast<unsigned long>(sizeBytes), width, height, &subsamp,
                          &colorspace) != 0) {
    return -EBADMSG;
  }
  return 0;
}

int MjpegDecoder::decodeToGray(const uint8_t* jpeg, std::size_t sizeBytes, uint8_t* out, int width,
                               int height, int strideBytes) {
  if (out == nullptr || width <= 0 || height <= 0 || strideBytes < width) return -EINVAL;
  int w = 0, h = 0;
  if (const int rc = peekSize(jpeg, sizeBytes, &w, &h); rc < 0) return rc;
  if (w != width || h != height) return -EINVAL;
  // TJPF_GRAY from a YCbCr JPEG decodes the luma component only: no colour conversion.
  // TJFLAG_STOPONWARNING turns "premature end of data" and friends into failures.
  const int rc =
      tjDecompress2(static_cast<tjhandle>(handle_), jpeg, static_cast<unsigned long>(sizeBytes),
                    out, width, strideBytes, height, TJPF_GRAY, TJFLAG_STOPONWARNING);
  return rc == 0 ? 0 : -EBADMSG;
}

}  // namespace edgetrack
