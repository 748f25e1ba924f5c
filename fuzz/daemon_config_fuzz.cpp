// SPDX-License-Identifier: Apache-2.0
// The daemon's configuration (edgetrackd --config) from arbitrary bytes, through parseConfig, the
// function loadConfig hands the file's text to. A configuration it accepts must come back from
// formatConfig as text it accepts again.
#include <cstddef>
#include <cstdint>
#include <string>

#include "apps/common/config.h"
#include "fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // In config/, so that relative layout and calibration paths of the seeds resolve.
  const std::string name = EDGETRACK_SOURCE_DIR "/config/fuzz.toml";
  std::string error;
  const auto config = edgetrack::parseConfig(text, name, &error);
  if (!config) return 0;
  const std::string formatted = edgetrack::formatConfig(*config);
  std::string again;
  edgetrack::fuzz::check(edgetrack::parseConfig(formatted, name, &again).has_value(),
                         "formatConfig's output is refused by parseConfig",
                         again + "\n--- formatted:\n" + formatted);
  return 0;
}
