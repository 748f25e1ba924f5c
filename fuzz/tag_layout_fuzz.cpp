// SPDX-License-Identifier: Apache-2.0
// Tagged-object layout files ([[target]] layout = ...) from arbitrary bytes, through
// parseTagLayout, the function loadTagLayout hands the file's text to. A layout it accepts must
// come back from formatTagLayout as text it accepts again.
#include <cstddef>
#include <cstdint>
#include <string>

#include "apps/common/tag_layout_file.h"
#include "fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;
  const auto layout = edgetrack::parseTagLayout(text, "fuzz.toml", &error);
  if (!layout) return 0;
  const std::string formatted = edgetrack::formatTagLayout(*layout);
  std::string again;
  edgetrack::fuzz::check(edgetrack::parseTagLayout(formatted, "fuzz.toml", &again).has_value(),
                         "formatTagLayout's output is refused by parseTagLayout",
                         again + "\n--- formatted:\n" + formatted);
  return 0;
}
