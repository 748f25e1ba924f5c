// SPDX-License-Identifier: Apache-2.0
// Reads a small text input file (configuration, layout, calibration) with its size bounded.
#pragma once

#include <cstddef>
#include <string>

namespace edgetrack {

/// The largest configuration, layout or calibration file we read: real ones are a few KiB, and
/// a parser fed gigabytes (or an endless /dev/zero) would only run out of memory.
inline constexpr std::size_t kMaxTextFileBytes = 1 << 20;

/// Reads the whole of `path` into *text. Only a regular file is read: a FIFO, a device
/// (/dev/zero), a directory or a socket is refused without blocking on it, and so is a file over
/// `maxBytes`. Returns false with *error (if non-null) "PATH: why".
bool readBoundedTextFile(const std::string& path, std::size_t maxBytes, std::string* text,
                         std::string* error);

}  // namespace edgetrack
