// SPDX-License-Identifier: Apache-2.0
// The loop-video test's scene on disk: frames (PGM), their ground truth and the host's poses.
#include "tests/capture/loop_scene.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numbers>
#include <sstream>

#include <fmt/format.h>

namespace edgetrack::test {

bool writePgm(const std::string& path, const uint8_t* data, int width, int height, int stride,
              std::string* error) {
  std::ofstream f(path, std::ios::binary);
  f << "P5\n" << width << ' ' << height << "\n255\n";
  for (int y = 0; y < height; ++y) {
    f.write(reinterpret_cast<const char*>(data + static_cast<std::ptrdiff_t>(y) * stride), width);
  }
  if (!f) {
    *error = path + ": cannot write";
    return false;
  }
  return true;
}

bool readPgm(const std::string& path, GrayImage* out, std::string* error) {
  std::ifstream f(path, std::ios::binary);
  std::string magic;
  int maxval = 0;
  f >> magic >> out->width >> out->height >> maxval;
  f.get();  // the single whitespace after maxval
  if (!f || magic != "P5" || maxval != 255 || out->width <= 0 || out->height <= 0) {
    *error = path + ": not an 8-bit binary PGM";
    return false;
  }
  out->pixels.resize(static_cast<std::size_t>(out->width) * out->height);
  f.read(reinterpret_cast<char*>(out->pixels.data()),
         static_cast<std::streamsize>(out->pixels.size()));
  if (!f) {
    *error = path + ": truncated";
    return false;
  }
  return true;
}

bool writePoseRows(const std::string& path, const std::vector<PoseRow>& rows, std::string* error) {
  std::ofstream f(path);
  for (const PoseRow& r : rows) {
    const Eigen::Vector3d& p = r.pose.positionM;
    const Eigen::Quaterniond& q = r.pose.orientation;
    f << fmt::format("{} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n",
                     r.frame, r.found ? 1 : 0, p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z(),
                     r.reprojectionErrorPx);
  }
  if (!f) {
    *error = path + ": cannot write";
    return false;
  }
  return true;
}

bool readPoseRows(const std::string& path, std::vector<PoseRow>* rows, std::string* error) {
  std::ifstream f(path);
  if (!f) {
    *error = path + ": cannot open";
    return false;
  }
  std::string line;
  int lineNo = 0;
  while (std::getline(f, line)) {
    ++lineNo;
    std::istringstream in(line);
    PoseRow r;
    int found = 0;
    double x, y, z, w, qx, qy, qz;
    if (!(in >> r.frame >> found >> x >> y >> z >> w >> qx >> qy >> qz >> r.reprojectionErrorPx)) {
      *error = fmt::format("{}:{}: not a pose row", path, lineNo);
      return false;
    }
    r.found = found != 0;
    r.pose.positionM = Eigen::Vector3d(x, y, z);
    r.pose.orientation = Eigen::Quaterniond(w, qx, qy, qz);
    rows->push_back(r);
  }
  return true;
}

double positionErrorM(const Pose& a, const Pose& b) { return (a.positionM - b.positionM).norm(); }

double rotationErrorDeg(const Pose& a, const Pose& b) {
  return a.orientation.normalized().angularDistance(b.orientation.normalized()) * 180.0 /
         std::numbers::pi;
}

std::string framePath(const std::string& dir, int index) {
  return fmt::format("{}/frame_{:04d}.pgm", dir, index);
}

}  // namespace edgetrack::test
