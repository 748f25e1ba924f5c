// SPDX-License-Identifier: Apache-2.0
// edgetrack-fuser's configuration from arbitrary bytes, through parseFuserConfig (loadFuserConfig
// hands it the file's text). A configuration it accepts must come back from formatFuserConfig as
// text it accepts again.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuser/fuser_config.h"
#include "fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // In config/, so that the seeds' relative extrinsics paths resolve.
  const std::string name = EDGETRACK_SOURCE_DIR "/config/fuzz.toml";
  std::string error;
  const auto config = edgetrack::parseFuserConfig(text, name, &error);
  if (!config) return 0;
  const std::string formatted = edgetrack::formatFuserConfig(*config);
  std::string again;
  edgetrack::fuzz::check(edgetrack::parseFuserConfig(formatted, name, &again).has_value(),
                         "formatFuserConfig's output is refused by parseFuserConfig",
                         again + "\n--- formatted:\n" + formatted);
  return 0;
}
