// SPDX-License-Identifier: Apache-2.0
// Names and sizes of the pixel formats a FrameView can carry.
#include "capture/frame.h"

namespace edgetrack {

const char* pixelFormatName(PixelFormat format) {
  switch (format) {
    case PixelFormat::kGray8:
      return "GREY";
    case PixelFormat::kRgb8:
      return "RGB3";
    case PixelFormat::kYuyv:
      return "YUYV";
    case PixelFormat::kMjpeg:
      return "MJPG";
  }
  return "unknown";
}

int bytesPerPixel(PixelFormat format) {
  switch (format) {
    case PixelFormat::kGray8:
      return 1;
    case PixelFormat::kRgb8:
      return 3;
    case PixelFormat::kYuyv:
      return 2;
    case PixelFormat::kMjpeg:
      return 0;
  }
  return 0;
}

}  // namespace edgetrack
