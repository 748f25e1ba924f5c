// SPDX-License-Identifier: Apache-2.0
// Test-bed presets (edgetrack sweep --preset FILE) from arbitrary bytes, through parsePreset, the
// function loadPresetFile hands the file's text to. An accepted preset is expanded into its
// samples when it has few enough (the sweep's first step), which must give every sample a finite
// pose.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_check.h"
#include "testbed/preset.h"

using namespace edgetrack;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;
  const auto preset = testbed::parsePreset(text, "fuzz.toml", &error);
  if (!preset) return 0;
  double samples = 0;
  for (const auto& b : preset->blocks) samples += double(b.steps) * b.positionsX * b.positionsY;
  if (samples > 2000) return 0;
  const CameraModel camera = testbed::presetCamera(*preset);
  fuzz::check(camera.validate().empty(), "presetCamera gave an invalid camera", camera.validate());
  const auto board = BoardSpec::parse(preset->boardText, &error);
  if (preset->target == testbed::TargetType::kBoard) {
    fuzz::check(board.has_value(), "an accepted board preset has an unusable board", error);
  }
  if (!board) return 0;
  for (const auto& s : testbed::expandPreset(*preset, camera, *board)) {
    const bool finite = std::isfinite(s.distanceM) && std::isfinite(s.uPx) && std::isfinite(s.vPx);
    fuzz::check(finite, "expandPreset gave a non-finite sample");
  }
  return 0;
}
