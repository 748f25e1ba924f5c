// SPDX-License-Identifier: Apache-2.0
// The [apriltag] table of a configuration or a test-bed preset: one schema, read in one place.
#pragma once

#include <string>

#include "common/toml_reader.h"
#include "tracker/apriltag.h"

namespace edgetrack {

/// Reads the [apriltag] table into `o`, keeping the values of keys not given: decimate (1-16),
/// blur_sigma (-10-10; negative sharpens), threads (1-64), refine_edges, sharpening (0-10),
/// min_white_black_diff (0-255), min_decision_margin (0-1000), max_hamming (0-2),
/// border_margin_px (0-1000), tracking, detect_budget_ms (0-10000), max_cpu_share (0-1).
/// Unknown keys and values out of range fail through the reader (file, line, key). The family
/// is not here: each target names its own.
void readAprilTagTable(TomlTableReader& r, AprilTagOptions& o);

/// The table as readAprilTagTable reads it back, every key written (with a trailing blank line).
std::string aprilTagTableText(const AprilTagOptions& o);

}  // namespace edgetrack
