// SPDX-License-Identifier: Apache-2.0
// Checked decoding of received raw buffers into edgetrack's LCM messages.
#pragma once

#include <cstddef>
#include <cstdint>

#include "edgetrack/lcmt_fused_target.hpp"
#include "edgetrack/lcmt_fusion_status.hpp"
#include "edgetrack/lcmt_pose.hpp"
#include "edgetrack/lcmt_status.hpp"
#include "edgetrack/lcmt_truth.hpp"

namespace edgetrack {

/// Decodes one message of the overload's type from @p size bytes at @p data into @p out. Never
/// reads outside the buffer, never allocates. @p out is unspecified after a failure.
///
/// LCM carries no checksum, so a flipped payload bit is caught only if it breaks the contract of a
/// field (finite numbers, unit quaternion, known kind/state, 0/1 booleans, counts in range).
/// Unknown flag bits are accepted so older consumers keep working when a flag is added.
///
/// @return 0; -EMSGSIZE if @p size is not the type's (fixed) encoded size (truncated, or trailing
///         bytes); -EBADMSG if the fingerprint is not the type's (another type, or a corrupted
///         header); -EDOM if a field breaks its contract; -EINVAL for a null @p out, or a null
///         @p data with a non-zero size.
int decode(const uint8_t* data, std::size_t size, lcmt_pose* out);
int decode(const uint8_t* data, std::size_t size, lcmt_status* out);
int decode(const uint8_t* data, std::size_t size, lcmt_truth* out);
int decode(const uint8_t* data, std::size_t size, lcmt_fused_target* out);
int decode(const uint8_t* data, std::size_t size, lcmt_fusion_status* out);

}  // namespace edgetrack
