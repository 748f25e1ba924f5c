// SPDX-License-Identifier: Apache-2.0
#include "tracker/checkerboard_detector.h"

#include <atomic>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "board_image.h"
#include "common/camera_model.h"

namespace edgetrack {
namespace {

using test::boardPoseFacing;
using test::renderBoard;

class CheckerboardDetectorTest : public ::testing::Test {
 protected:
  const BoardSpec board_{9, 6, 0.005};
  const CameraModel camera_ = CameraModel::fromVerticalFov(1920, 1080, 60.0);
  CheckerboardDetector dut_{9, 6};
};

TEST_F(CheckerboardDetectorTest, FindsEveryCornerOfANearAndAFarBoard) {
  for (const double distance : {0.25, 0.7}) {
    const Pose truth = boardPoseFacing(board_, distance, RollPitchYaw{0.35, 0.5, -0.25});
    const cv::Mat image = renderBoard(board_, truth, camera_);
    std::vector<cv::Point2f> corners;
    ASSERT_EQ(dut_.detect(image, corners), DetectStatus::kFound) << distance << " m";
    ASSERT_EQ(corners.size(), 54u);
    // Each corner is within a pixel of a projected board corner (the order is fixed later).
    std::vector<cv::Point2f> expected;
    for (const cv::Point3f& o : board_.objectPoints()) {
      const Eigen::Vector3d p =
          truth.orientation * Eigen::Vector3d(o.x, o.y, o.z) + truth.positionM;
      expected.emplace_back(static_cast<float>(camera_.fx * p.x() / p.z() + camera_.cx),
                            static_cast<float>(camera_.fy * p.y() / p.z() + camera_.cy));
    }
    for (const cv::Point2f& c : corners) {
      double best = 1e9;
      for (const cv::Point2f& e : expected) best = std::min(best, cv::norm(c - e));
      EXPECT_LT(best, 1.0) << distance << " m: " << c;
    }
  }
}

TEST_F(CheckerboardDetectorTest, FindsNothingOnABlankOrNoisyFrame) {
  std::vector<cv::Point2f> corners;
  const cv::Mat blank(1080, 1920, CV_8UC1, cv::Scalar(120));
  EXPECT_EQ(dut_.detect(blank, corners), DetectStatus::kNotFound);
  cv::Mat noise(1080, 1920, CV_8UC1);
  cv::RNG(3).fill(noise, cv::RNG::NORMAL, 120, 16);
  EXPECT_EQ(dut_.detect(noise, corners), DetectStatus::kNotFound);
  EXPECT_TRUE(corners.empty());
}

TEST_F(CheckerboardDetectorTest, ARaisedFlagOrAPastDeadlineStopsIt) {
  const cv::Mat image =
      renderBoard(board_, boardPoseFacing(board_, 0.3, RollPitchYaw{0, 0, 0}), camera_);
  std::vector<cv::Point2f> corners;
  std::atomic<bool> flag{true};
  SearchStop stop;
  stop.flag = &flag;
  EXPECT_EQ(dut_.detect(image, corners, stop), DetectStatus::kCancelled);
  EXPECT_TRUE(corners.empty());
  SearchStop late;
  late.deadline = std::chrono::steady_clock::now() - std::chrono::milliseconds(1);
  EXPECT_EQ(dut_.detect(image, corners, late), DetectStatus::kCancelled);
  // And the same detector still finds the board when let run.
  EXPECT_EQ(dut_.detect(image, corners), DetectStatus::kFound);
}

// A larger board holds many 9 x 6 grids: none of them is the answer.
TEST_F(CheckerboardDetectorTest, ALargerBoardIsNotTakenForOurs) {
  const BoardSpec other{11, 8, 0.004};
  const cv::Mat image =
      renderBoard(other, boardPoseFacing(other, 0.3, RollPitchYaw{0, 0.2, 0}), camera_);
  std::vector<cv::Point2f> corners;
  EXPECT_EQ(dut_.detect(image, corners), DetectStatus::kNotFound);
  CheckerboardDetector itsOwn(11, 8);  // the control: the image holds a findable board
  EXPECT_EQ(itsOwn.detect(image, corners), DetectStatus::kFound);
}

}  // namespace
}  // namespace edgetrack
