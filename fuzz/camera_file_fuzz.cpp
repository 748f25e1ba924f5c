// SPDX-License-Identifier: Apache-2.0
// Camera files (OpenCV's calibration YAML or XML, ROS camera_info YAML) from arbitrary bytes,
// through parseCameraFile, the function loadCameraFile hands the file's text to. A model it
// accepts must pass CameraModel::validate().
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_check.h"
#include "tracker/camera_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;
  const auto model = edgetrack::parseCameraFile(std::move(text), "fuzz.yaml", &error);
  if (model) {
    const std::string why = model->validate();
    edgetrack::fuzz::check(why.empty(), "parseCameraFile accepted an invalid camera", why);
  }
  return 0;
}
