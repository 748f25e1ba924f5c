// SPDX-License-Identifier: Apache-2.0
// edgetrack render: writes synthetic frames, their ground truth and the exact camera file.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "apps/common/config.h"
#include "apps/common/exit_codes.h"
#include "apps/common/setup.h"
#include "apps/edgetrack/commands.h"
#include "apps/edgetrack/progress.h"
#include "tracker/camera_file.h"

namespace edgetrack {
namespace {

struct RenderOptions {
  std::string configPath;
  std::string outDir;
  long count = 1;
  bool progress = false;  // progress lines on stderr even when it is not a terminal
};

constexpr const char* kDefaultConfig = R"(
[source]
kind = "sim"
[[target]]
id = 1
)";

int runRender(const RenderOptions& o) {
  std::string error;
  auto config = o.configPath.empty() ? parseConfig(kDefaultConfig, "(defaults)", &error)
                                     : loadConfig(o.configPath, &error);
  if (!config) {
    std::fprintf(stderr, "edgetrack render: %s\n", error.c_str());
    return kExitConfig;
  }
  config->sim.realtime = false;  // files, not a live stream: as fast as it renders
  auto parts = buildPipelineParts(*config, &error);
  if (!parts) {
    std::fprintf(stderr, "edgetrack render: %s\n", error.c_str());
    return kExitConfig;
  }
  std::error_code ec;
  std::filesystem::create_directories(o.outDir, ec);
  if (ec) {
    std::fprintf(stderr, "edgetrack render: %s: %s\n", o.outDir.c_str(), ec.message().c_str());
    return kExitRuntime;
  }
  const std::filesystem::path out(o.outDir);
  // The camera the frames were rendered with, exactly, so `edgetrack pose` can read them back.
  if (!saveCameraFile((out / "camera.yaml").string(), simCamera(config->sim), 0.0, &error)) {
    std::fprintf(stderr, "edgetrack render: %s\n", error.c_str());
    return kExitRuntime;
  }
  std::ofstream truthFile(out / "truth.jsonl");
  FrameSource& source = *parts->source;
  if (const int rc = source.start(); rc < 0) {
    std::fprintf(stderr, "edgetrack render: cannot start the synthetic camera: %s\n",
                 std::strerror(-rc));
    return kExitRuntime;
  }
  ProgressLine line("render", "frames written", o.count, o.progress);
  for (long i = 0; i < o.count; ++i) {
    FrameView view;
    const int rc = source.dequeue(view, 10000);
    if (rc < 0) {
      std::fprintf(stderr, "edgetrack render: frame %ld: %s\n", i, std::strerror(-rc));
      return kExitRuntime;
    }
    FrameLease lease(source, view);
    const cv::Mat image(view.height, view.width, CV_8UC1, const_cast<uint8_t*>(view.data),
                        static_cast<std::size_t>(view.strideBytes));
    const std::string name = fmt::format("frame_{:06d}.png", i);
    if (!cv::imwrite((out / name).string(), image)) {
      std::fprintf(stderr, "edgetrack render: cannot write %s\n", (out / name).c_str());
      return kExitRuntime;
    }
    nlohmann::json targets = nlohmann::json::array();
    for (uint32_t k = 0; view.truth != nullptr && k < view.truth->count; ++k) {
      const TruthPose& t = view.truth->targets[k];
      const Eigen::Quaterniond q = t.pose.orientation.normalized();
      const double s = q.w() < 0 ? -1.0 : 1.0;
      targets.push_back(
          {{"target_id", t.targetId},
           {"position_m", {t.pose.positionM.x(), t.pose.positionM.y(), t.pose.positionM.z()}},
           {"orientation_wxyz", {s * q.w(), s * q.x(), s * q.y(), s * q.z()}}});
    }
    truthFile
        << nlohmann::json{{"image", name}, {"sequence", view.sequence}, {"targets", targets}}.dump()
        << '\n';
    line.update(i + 1);
  }
  source.stop();
  truthFile.close();
  if (!truthFile) {
    std::fprintf(stderr, "edgetrack render: cannot write %s\n", (out / "truth.jsonl").c_str());
    return kExitRuntime;
  }
  std::printf("wrote %ld frame(s), truth.jsonl and camera.yaml to %s\n", o.count, o.outDir.c_str());
  return kExitOk;
}

}  // namespace

CommandRunner addRenderCommand(CLI::App& app) {
  auto options = std::make_shared<RenderOptions>();
  CLI::App* sub = app.add_subcommand(
      "render", "write synthetic frames (PNG), their ground truth (truth.jsonl) and camera.yaml");
  sub->add_option("-c,--config", options->configPath,
                  "an edgetrackd configuration whose synthetic source and targets to render "
                  "(default: the prototype's board and camera on the scripted path)");
  sub->add_option("-o,--out", options->outDir, "output folder")->required();
  sub->add_option("-n,--count", options->count, "frames")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_flag("--progress", options->progress,
                "progress lines on stderr every second even when it is not a terminal");
  return [options] { return runRender(*options); };
}

}  // namespace edgetrack
