// SPDX-License-Identifier: Apache-2.0
// Writes the fuzz targets' seed corpora: `make_seeds SOURCE_DIR OUT_DIR` fills OUT_DIR/<target>/
// with the repository's own files (configurations, layouts, presets) and with generated inputs
// (encoded LCM messages, camera files, JPEGs, frames showing a board or a tag).
#include <turbojpeg.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "fuzz/tracker_fuzz.h"
#include "tests/tracker/tag_image.h"
#include "tests/transport/sample_messages.h"
#include "tracker/camera_file.h"

namespace fs = std::filesystem;
using namespace edgetrack;

namespace {

void write(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
}

void write(const fs::path& path, const std::string& text) {
  write(path, std::vector<uint8_t>(text.begin(), text.end()));
}

// Every *.toml under `dir` (recursively) into `out`, named after its path below the source.
void copyToml(const fs::path& source, const fs::path& dir, const fs::path& out) {
  for (const auto& e : fs::recursive_directory_iterator(source / dir)) {
    if (!e.is_regular_file() || e.path().extension() != ".toml") continue;
    std::string name = fs::relative(e.path(), source).string();
    for (char& c : name) c = c == '/' ? '_' : c;
    fs::copy_file(e.path(), out / name, fs::copy_options::overwrite_existing);
  }
}

template <typename Message>
void writeMessage(const fs::path& path, const Message& m) {
  std::vector<uint8_t> bytes(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  write(path, bytes);
}

// A JPEG of a gradient, behind the mjpeg target's header (its own size, the peeked-size flag).
std::vector<uint8_t> jpegInput(int width, int height, int subsampling, int pixelFormat) {
  const int channels = pixelFormat == TJPF_GRAY ? 1 : 3;
  std::vector<uint8_t> pixels(static_cast<std::size_t>(width) * height * channels);
  for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<uint8_t>(i * 7 % 251);
  tjhandle h = tjInitCompress();
  unsigned char* jpeg = nullptr;
  unsigned long size = 0;
  tjCompress2(h, pixels.data(), width, 0, height, pixelFormat, &jpeg, &size, subsampling, 75, 0);
  std::vector<uint8_t> in{static_cast<uint8_t>((width - 1) & 0xff),
                          static_cast<uint8_t>((width - 1) >> 8),
                          static_cast<uint8_t>((height - 1) & 0xff),
                          static_cast<uint8_t>((height - 1) >> 8),
                          3,
                          1};
  in.insert(in.end(), jpeg, jpeg + size);
  tjFree(jpeg);
  tjDestroy(h);
  return in;
}

// An axis-aligned 6 x 5 squares board (5x4 inner corners) on a grey frame, in a white margin.
std::vector<uint8_t> boardFrame(int width, int height, int squarePx, int x0, int y0) {
  std::vector<uint8_t> px(static_cast<std::size_t>(width) * height, 120);
  for (int y = y0 - squarePx; y < y0 + 6 * squarePx; ++y) {
    for (int x = x0 - squarePx; x < x0 + 7 * squarePx; ++x) {
      if (x < 0 || y < 0 || x >= width || y >= height) continue;
      const int i = (x - x0) / squarePx, j = (y - y0) / squarePx;
      const bool inside = x >= x0 && y >= y0 && i < 6 && j < 5;
      px[static_cast<std::size_t>(y) * width + x] = inside && (i + j) % 2 == 0 ? 30 : 220;
    }
  }
  return px;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_seeds SOURCE_DIR OUT_DIR\n");
    return 2;
  }
  const fs::path source = argv[1], out = argv[2];
  for (const char* t :
       {"daemon_config", "tag_layout", "camera_file", "mjpeg", "lcm_decode", "preset",
        "fuser_config", "udpm", "tracker_checkerboard", "tracker_apriltag"}) {
    fs::create_directories(out / t);
  }

  // Text files: the repository's own.
  for (const auto& e : fs::directory_iterator(source / "config")) {
    if (e.path().extension() == ".toml" && e.path().filename() != "fuser.toml") {
      fs::copy_file(e.path(), out / "daemon_config" / e.path().filename(),
                    fs::copy_options::overwrite_existing);
    }
  }
  fs::copy_file(source / "config/fuser.toml", out / "fuser_config/fuser.toml",
                fs::copy_options::overwrite_existing);
  copyToml(source, "presets/objects", out / "tag_layout");
  copyToml(source, "presets", out / "preset");
  fs::remove(out / "preset/presets_objects_cube50.toml");
  fs::remove(out / "preset/presets_objects_plate3.toml");

  // Camera files: both layouts as saveCameraFile and saveRosCameraFile write them, and XML.
  CameraModel camera = CameraModel::fromVerticalFov(640, 480, 60.0);
  camera.distortion = {-0.1, 0.01, 0.001, -0.002, 0.003};
  std::string error;
  if (!saveCameraFile((out / "camera_file/opencv.yaml").string(), camera, 0.21, &error) ||
      !saveRosCameraFile((out / "camera_file/ros.yaml").string(), camera, "cam0", &error)) {
    std::fprintf(stderr, "make_seeds: %s\n", error.c_str());
    return 1;
  }
  write(out / "camera_file/opencv.xml",
        std::string("<?xml version=\"1.0\"?>\n<opencv_storage>\n<image_width>640</image_width>\n"
                    "<image_height>480</image_height>\n"
                    "<camera_matrix type_id=\"opencv-matrix\"><rows>3</rows><cols>3</cols>"
                    "<dt>d</dt>\n<data>500. 0. 319.5 0. 510. 239.5 0. 0. 1.</data>"
                    "</camera_matrix>\n"
                    "<distortion_coefficients type_id=\"opencv-matrix\"><rows>5</rows>"
                    "<cols>1</cols><dt>d</dt>\n<data>-0.1 0.01 0.001 -0.002 0.003</data>"
                    "</distortion_coefficients>\n</opencv_storage>\n"));

  // LCM messages, every type.
  writeMessage(out / "lcm_decode/pose", test::samplePose());
  writeMessage(out / "lcm_decode/status", test::sampleStatus());
  writeMessage(out / "lcm_decode/truth", test::sampleTruth());
  writeMessage(out / "lcm_decode/fused_target", test::sampleFusedTarget());
  writeMessage(out / "lcm_decode/fusion_status", test::sampleFusionStatus());

  // udpm datagrams: a whole pose in one short message (LC02), then split in two fragments (LC03).
  {
    const lcmt_pose pose = test::samplePose();
    std::vector<uint8_t> payload(static_cast<std::size_t>(pose.getEncodedSize()));
    pose.encode(payload.data(), 0, static_cast<int>(payload.size()));
    const std::string channel = "EDGETRACK_POSE";
    const auto be32 = [](std::vector<uint8_t>& v, uint32_t x) {
      for (int s = 24; s >= 0; s -= 8) v.push_back(static_cast<uint8_t>(x >> s));
    };
    const auto datagram = [](std::vector<uint8_t>& in, const std::vector<uint8_t>& d) {
      in.push_back(static_cast<uint8_t>(d.size() & 0xff));
      in.push_back(static_cast<uint8_t>(d.size() >> 8));
      in.push_back(0);
      in.insert(in.end(), d.begin(), d.end());
    };
    std::vector<uint8_t> shortMessage;
    be32(shortMessage, 0x4c433032);  // "LC02"
    be32(shortMessage, 1);
    shortMessage.insert(shortMessage.end(), channel.begin(), channel.end());
    shortMessage.push_back(0);
    shortMessage.insert(shortMessage.end(), payload.begin(), payload.end());
    std::vector<uint8_t> in;
    datagram(in, shortMessage);
    write(out / "udpm/short", in);

    // LC03: magic, sequence, total size, fragment offset, fragment number, count; the first
    // fragment carries the channel.
    const std::size_t half = payload.size() / 2;
    std::vector<uint8_t> first, second;
    be32(first, 0x4c433033);
    be32(first, 2);
    be32(first, static_cast<uint32_t>(payload.size()));
    be32(first, 0);
    first.push_back(0);
    first.push_back(0);
    first.push_back(0);
    first.push_back(2);
    first.insert(first.end(), channel.begin(), channel.end());
    first.push_back(0);
    first.insert(first.end(), payload.begin(), payload.begin() + half);
    be32(second, 0x4c433033);
    be32(second, 2);
    be32(second, static_cast<uint32_t>(payload.size()));
    be32(second, static_cast<uint32_t>(half));
    second.push_back(0);
    second.push_back(1);
    second.push_back(0);
    second.push_back(2);
    second.insert(second.end(), payload.begin() + half, payload.end());
    in.clear();
    datagram(in, first);
    datagram(in, second);
    write(out / "udpm/fragments", in);
  }

  // JPEGs: gray, 4:2:0 and 4:4:4 colour.
  write(out / "mjpeg/gray", jpegInput(64, 48, TJSAMP_GRAY, TJPF_GRAY));
  write(out / "mjpeg/420", jpegInput(32, 32, TJSAMP_420, TJPF_RGB));
  write(out / "mjpeg/444", jpegInput(40, 24, TJSAMP_444, TJPF_RGB));

  // Frames the trackers find something in, tracked a second time, and a small blank one.
  const std::vector<uint8_t> board = boardFrame(320, 240, 20, 90, 70);
  write(out / "tracker_checkerboard/board", fuzz::frameInput(320, 240, fuzz::kTwice, board.data()));
  const std::vector<uint8_t> small = boardFrame(96, 80, 8, 20, 18);
  write(out / "tracker_checkerboard/small", fuzz::frameInput(96, 80, 0, small.data()));
  const std::vector<uint8_t> blank(64 * 48, 128);
  write(out / "tracker_checkerboard/blank", fuzz::frameInput(64, 48, 0, blank.data()));
  write(out / "tracker_apriltag/blank", fuzz::frameInput(64, 48, 0, blank.data()));

  const CameraModel tagCamera = CameraModel::fromVerticalFov(320, 240, 60.0);
  test::SceneTag tag;
  tag.tagToCamera = test::tagPoseFacing(0.15, RollPitchYaw{0.2, 0.3, 0.1});
  const cv::Mat tagImage = test::renderTags({tag}, tagCamera);
  write(out / "tracker_apriltag/tag", fuzz::frameInput(320, 240, fuzz::kTwice, tagImage.data));
  return 0;
}
