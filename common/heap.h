// SPDX-License-Identifier: Apache-2.0
// The heap settings the frame path needs, applied once at start-up by each program.
#pragma once

#include <malloc.h>

namespace edgetrack {

/// By default glibc serves large blocks (over 128 KiB, grown dynamically) with fresh mmap()s and
/// gives them back with munmap(): OpenCV's per-frame 1080p scratch buffers then cost page faults
/// on every frame (measured: 80-170 ms instead of ~7 ms per frame without a board). Keeping such
/// blocks in the heap and not trimming it lets them be reused frame after frame.
inline void configureHeapForFrames() {
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
}

}  // namespace edgetrack
