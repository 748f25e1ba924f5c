// SPDX-License-Identifier: Apache-2.0
// `edgetrack extrinsics` as a user runs it: rendered images on disk in, extrinsics files out.
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "board_views.h"
#include "fusion/extrinsics.h"
#include "tracker/camera_file.h"

namespace edgetrack {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180;

class ExtrinsicsCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("extrinsics_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    board_ = *BoardSpec::parse("9x6:0.025", nullptr);
    camera_ = CameraModel::fromVerticalFov(960, 540, 40.0);
    ASSERT_TRUE(saveCameraFile((dir_ / "camera.yaml").string(), camera_, -1, nullptr));
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Runs edgetrack with `args`; returns its exit code, its output in *output.
  int run(const std::string& args, std::string* output) {
    const std::string log = (dir_ / "out.txt").string();
    const std::string command = fmt::format("{} {} >{} 2>&1", EDGETRACK_BINARY, args, log);
    const int status = std::system(command.c_str());
    std::ifstream in(log);
    output->assign(std::istreambuf_iterator<char>(in), {});
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  std::filesystem::path dir_;
  BoardSpec board_;
  CameraModel camera_;
};

TEST_F(ExtrinsicsCliTest, ReferenceWritesTheCameraAndRefusesAMovingTarget) {
  Pose worldFromTarget;
  worldFromTarget.positionM = Eigen::Vector3d(0.3, 0.1, 0.0);
  worldFromTarget.orientation = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d centre = worldFromTarget.isometry() * Eigen::Vector3d(0.1, 0.0625, 0);
  const Pose worldFromCamera =
      test::cameraLookingAt(centre + Eigen::Vector3d(0.3, -0.2, -0.9), centre);
  const auto renderFrames = [&](const std::filesystem::path& folder, int n, double creepM) {
    std::filesystem::create_directories(folder);
    for (int i = 0; i < n; ++i) {
      Pose target = worldFromTarget;
      target.positionM.x() += creepM * i;
      const Pose cameraFromTarget =
          Pose::fromIsometry(worldFromCamera.isometry().inverse() * target.isometry());
      ASSERT_TRUE(
          cv::imwrite((folder / fmt::format("{:03d}.png", i)).string(),
                      test::renderBoardView(board_, cameraFromTarget, camera_, 1.0, i + 1)));
    }
  };
  renderFrames(dir_ / "still", 12, 0);
  renderFrames(dir_ / "moving", 12, 0.4e-3);
  const Eigen::Quaterniond q = worldFromTarget.orientation;
  const std::string common = fmt::format(
      "extrinsics reference --camera {} --board 9x6:0.025 --camera-id 4 --target-pose "
      "{} {} {} {} {} {} {}",
      (dir_ / "camera.yaml").string(), worldFromTarget.positionM.x(), worldFromTarget.positionM.y(),
      worldFromTarget.positionM.z(), q.w(), q.x(), q.y(), q.z());
  const std::string out = (dir_ / "cam4.yaml").string();
  std::string output;
  ASSERT_EQ(run(common + " --images " + (dir_ / "still").string() + " -o " + out, &output), 0)
      << output;
  std::printf("%s", output.c_str());
  std::string error;
  const auto e = loadExtrinsicsFile(out, &error);
  ASSERT_TRUE(e) << error;
  EXPECT_EQ(e->cameraId, 4);
  EXPECT_LT((e->worldFromCamera.positionM - worldFromCamera.positionM).norm(), 1e-3);
  EXPECT_LT(rotationAngleBetween(e->worldFromCamera.orientation, worldFromCamera.orientation),
            0.05 * kDeg);
  EXPECT_GT(e->covariance(0, 0), 0);
  EXPECT_NE(e->method.find("reference target"), std::string::npos) << e->method;

  EXPECT_EQ(run(common + " --images " + (dir_ / "moving").string(), &output), 65) << output;
  EXPECT_NE(output.find("the target moved"), std::string::npos) << output;
  EXPECT_EQ(run(common + " --min-frames 20 --images " + (dir_ / "still").string(), &output), 65)
      << output;
  EXPECT_NE(output.find("only 12 frames"), std::string::npos) << output;
  EXPECT_EQ(run(common + " --images " + (dir_ / "still").string() + " --lcm", &output), 64)
      << output;
}

TEST_F(ExtrinsicsCliTest, JointWritesOneFilePerCamera) {
  const Eigen::Vector3d centre(0, 0, 1.0);
  const double angles[3] = {0, 50, 100};
  Pose worldFromCamera[3];
  for (int c = 0; c < 3; ++c) {
    const Eigen::Vector3d dir(std::sin(angles[c] * kDeg), 0, -std::cos(angles[c] * kDeg));
    worldFromCamera[c] = test::cameraLookingAt(centre + 1.0 * dir, centre);
    std::filesystem::create_directories(dir_ / "views" / fmt::format("cam{}", 10 + c));
  }
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int f = 0; f < 12; ++f) {
    const double facing = 50 + 15 * u(rng);
    const Eigen::Vector3d n(std::sin(facing * kDeg), 0.15 * u(rng), -std::cos(facing * kDeg));
    const Pose worldFromTarget = test::boardFacing(
        board_, centre + Eigen::Vector3d(0.08 * u(rng), 0.05 * u(rng), 0.08 * u(rng)), n);
    for (int c = 0; c < 3; ++c) {
      const Pose cameraFromTarget =
          Pose::fromIsometry(worldFromCamera[c].isometry().inverse() * worldFromTarget.isometry());
      ASSERT_TRUE(cv::imwrite(
          (dir_ / "views" / fmt::format("cam{}", 10 + c) / fmt::format("{:03d}.png", f)).string(),
          test::renderBoardView(board_, cameraFromTarget, camera_, 1.0, 10 * f + c)));
    }
  }
  std::string args = fmt::format("extrinsics joint --board 9x6:0.025 --images {} -o {}",
                                 (dir_ / "views").string(), (dir_ / "extrinsics").string());
  for (int c = 0; c < 3; ++c)
    args += fmt::format(" --camera {}={}", 10 + c, (dir_ / "camera.yaml").string());
  std::string output;
  ASSERT_EQ(run(args, &output), 0) << output;
  std::printf("%s", output.c_str());
  for (int c = 0; c < 3; ++c) {
    std::string error;
    const auto e = loadExtrinsicsFile(
        (dir_ / "extrinsics" / fmt::format("cam{}.yaml", 10 + c)).string(), &error);
    ASSERT_TRUE(e) << error;
    EXPECT_EQ(e->cameraId, 10 + c);
    EXPECT_LT((e->worldFromCamera.positionM - worldFromCamera[c].positionM).norm(), 1e-3) << c;
    EXPECT_LT(rotationAngleBetween(e->worldFromCamera.orientation, worldFromCamera[c].orientation),
              0.05 * kDeg)
        << c;
  }
  EXPECT_EQ(run(fmt::format("extrinsics joint --images {} --camera 10={}",
                            (dir_ / "views").string(), (dir_ / "camera.yaml").string()),
                &output),
            64)
      << output;
}

}  // namespace
}  // namespace edgetrack
