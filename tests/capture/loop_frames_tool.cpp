// SPDX-License-Identifier: Apache-2.0
// Host side of the loop-video test: renders the scene and poses its frames fed directly.
//
//   capture_loop_frames OUT_DIR [COUNT]
// Renders COUNT 1920x1080 frames of the synthetic camera (the daemon's sim source, the scripted
// path, one 9x6 board), writes them as PGM with truth.txt and camera.yaml, and tracks the same
// frames here on the host (host_poses.txt, makeStillTracker): the VM feeds the frames
// through vivid's HDMI loop and compares its poses with both. The VM has no EGL, so the
// rendering happens here.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "apps/common/config.h"
#include "apps/common/setup.h"
#include "tests/capture/loop_scene.h"
#include "tests/capture/still_tracker.h"
#include "tracker/camera_file.h"

namespace edgetrack {
namespace {

// Frames 0.5 s of the path apart, so that the board is seen at different distances and tilts.
constexpr const char* kConfig = R"(
[source]
kind = "sim"
[source.sim]
width = 1920
height = 1080
fps = 2.0
realtime = false
[[target]]
id = 1
)";

int run(const std::string& outDir, int count) {
  std::string error;
  auto config = parseConfig(kConfig, "(loop scene)", &error);
  if (!config) {
    std::fprintf(stderr, "capture_loop_frames: %s\n", error.c_str());
    return 1;
  }
  auto parts = buildPipelineParts(*config, &error);
  if (!parts) {
    std::fprintf(stderr, "capture_loop_frames: %s\n", error.c_str());
    return 1;
  }
  std::filesystem::create_directories(outDir);
  if (!saveCameraFile(outDir + "/" + test::kCameraFile, simCamera(config->sim), 0.0, &error)) {
    std::fprintf(stderr, "capture_loop_frames: %s\n", error.c_str());
    return 1;
  }
  auto tracker = test::makeStillTracker(*config, parts->camera, &error);
  if (!tracker) {
    std::fprintf(stderr, "capture_loop_frames: %s\n", error.c_str());
    return 1;
  }
  FrameSource& source = *parts->source;
  if (const int rc = source.start(); rc < 0) {
    std::fprintf(stderr, "capture_loop_frames: the synthetic camera: %s\n", std::strerror(-rc));
    return 1;
  }
  std::vector<test::PoseRow> truth, host;
  TrackResult result;
  for (int i = 0; i < count; ++i) {
    FrameView view;
    if (const int rc = source.dequeue(view, 10000); rc < 0) {
      std::fprintf(stderr, "capture_loop_frames: frame %d: %s\n", i, std::strerror(-rc));
      return 1;
    }
    FrameLease lease(source, view);
    if (!test::writePgm(test::framePath(outDir, i), view.data, view.width, view.height,
                        view.strideBytes, &error)) {
      std::fprintf(stderr, "capture_loop_frames: %s\n", error.c_str());
      return 1;
    }
    if (view.truth == nullptr || view.truth->count != 1) {
      std::fprintf(stderr, "capture_loop_frames: frame %d has no ground truth\n", i);
      return 1;
    }
    truth.push_back({i, true, view.truth->targets[0].pose, 0.0});
    // Fed directly: the configured targets, on the frame as rendered.
    const int trackRc = tracker->process(view, result);
    const TargetObservation& obs = result.targets[0];
    host.push_back({i, trackRc == 0 && obs.found, obs.pose, obs.reprojectionErrorPx});
  }
  source.stop();
  if (!test::writePoseRows(outDir + "/" + test::kTruthFile, truth, &error) ||
      !test::writePoseRows(outDir + "/" + test::kHostPosesFile, host, &error)) {
    std::fprintf(stderr, "capture_loop_frames: %s\n", error.c_str());
    return 1;
  }
  int found = 0;
  for (const auto& r : host) found += r.found ? 1 : 0;
  std::printf("capture_loop_frames: %d frames in %s, board found directly in %d\n", count,
              outDir.c_str(), found);
  return 0;
}

}  // namespace
}  // namespace edgetrack

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: capture_loop_frames OUT_DIR [COUNT]\n");
    return 2;
  }
  return edgetrack::run(argv[1], argc > 2 ? std::atoi(argv[2]) : 12);
}
