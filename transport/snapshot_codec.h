// SPDX-License-Identifier: Apache-2.0
// lcmt_snapshot on the wire: checked decoding, and the encoded size of its fixed header.
#pragma once

#include <cstddef>
#include <cstdint>

#include "edgetrack/lcmt_snapshot.hpp"

namespace edgetrack {

/// Bytes of an encoded lcmt_snapshot before its JPEG bytes: the fingerprint and the fixed fields.
inline constexpr std::size_t kSnapshotHeaderBytes = 8 + 8 + 8 + 4 + 4 + 4 + 4;

/// Decodes one lcmt_snapshot from @p size bytes at @p data into @p out (whose jpeg it resizes:
/// this allocates, unlike transport/decode.h's fixed-size types). Never reads outside the buffer.
/// @return 0; -EMSGSIZE when @p size is shorter than the header or is not the header plus
///         jpeg_size; -EBADMSG for another type's fingerprint; -EDOM when a field breaks its
///         contract (width or height outside 1..MAX_SIDE, jpeg_size outside 1..MAX_JPEG_BYTES,
///         negative sequence or utime, or JPEG bytes that do not start with a JPEG's SOI marker);
///         -EINVAL for a null @p out or @p data.
int decodeSnapshot(const uint8_t* data, std::size_t size, lcmt_snapshot* out);

}  // namespace edgetrack
