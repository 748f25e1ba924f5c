// SPDX-License-Identifier: Apache-2.0
// Tests that the test renderer draws the board convention of board.h, independently of the tracker.
#include "board_image.h"

#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

namespace edgetrack::test {
namespace {

class BoardImageTest : public ::testing::Test {
 protected:
  // Grey level at the pixel where board point (x, y) in squares projects.
  int sampleAt(const cv::Mat& image, const Pose& pose, double xSquares, double ySquares) const {
    double rvec[3];
    double tvec[3];
    pose.toRvecTvec(rvec, tvec);
    const cv::Matx33d k(camera_.fx, 0, camera_.cx, 0, camera_.fy, camera_.cy, 0, 0, 1);
    std::vector<cv::Point3d> object{
        {xSquares * board_.squareSizeM, ySquares * board_.squareSizeM, 0}};
    std::vector<cv::Point2d> image2d;
    cv::projectPoints(object, cv::Vec3d(rvec), cv::Vec3d(tvec), k, cv::noArray(), image2d);
    const int u = static_cast<int>(std::lround(image2d[0].x));
    const int v = static_cast<int>(std::lround(image2d[0].y));
    EXPECT_TRUE(u >= 0 && v >= 0 && u < image.cols && v < image.rows);
    return image.at<uint8_t>(v, u);
  }

  const BoardSpec board_{9, 6, 0.01};
  const CameraModel camera_ = CameraModel::fromVerticalFov(640, 480, 60.0);
};

TEST_F(BoardImageTest, DrawsSquaresMarginAndBackgroundWhereTheConventionPutsThem) {
  const Pose pose = boardPoseFacing(board_, 0.3, {});
  const cv::Mat dut_ = renderBoard(board_, pose, camera_);
  ASSERT_EQ(dut_.size(), cv::Size(640, 480));
  EXPECT_EQ(sampleAt(dut_, pose, -0.5, -0.5), 30);   // square (0, 0): black corner
  EXPECT_EQ(sampleAt(dut_, pose, 0.5, -0.5), 220);   // square (1, 0)
  EXPECT_EQ(sampleAt(dut_, pose, 0.5, 0.5), 30);     // square (1, 1)
  EXPECT_EQ(sampleAt(dut_, pose, 1.5, 0.5), 220);    // square (2, 1)
  EXPECT_EQ(sampleAt(dut_, pose, 8.5, 5.5), 220);    // square (9, 6): far corner is white
  EXPECT_EQ(sampleAt(dut_, pose, -1.5, 2.5), 220);   // margin
  EXPECT_EQ(sampleAt(dut_, pose, 9.5, 6.5), 220);    // margin corner
  EXPECT_EQ(sampleAt(dut_, pose, 10.5, 3.0), 120);   // background beyond the margin
  EXPECT_EQ(sampleAt(dut_, pose, -3.0, -3.0), 120);  // background
}

TEST_F(BoardImageTest, IdentityOrientationShowsXRightAndYDown) {
  const Pose pose = boardPoseFacing(board_, 0.3, {});
  const cv::Mat dut_ = renderBoard(board_, pose, camera_);
  // The black corner square is at the top left of a facing board.
  const int cx = static_cast<int>(camera_.cx);
  const int cy = static_cast<int>(camera_.cy);
  const double halfW = 0.5 * 8 * board_.squareSizeM * camera_.fx / 0.3;
  const double halfH = 0.5 * 5 * board_.squareSizeM * camera_.fy / 0.3;
  const double square = board_.squareSizeM * camera_.fx / 0.3;
  EXPECT_EQ(dut_.at<uint8_t>(static_cast<int>(cy - halfH - 0.5 * square),
                             static_cast<int>(cx - halfW - 0.5 * square)),
            30);
  EXPECT_EQ(dut_.at<uint8_t>(static_cast<int>(cy + halfH + 0.5 * square),
                             static_cast<int>(cx + halfW + 0.5 * square)),
            220);
}

TEST_F(BoardImageTest, EdgePixelsAreAntialiased) {
  const Pose pose = boardPoseFacing(board_, 0.3, {0.3, 0.2, 0.1});
  const cv::Mat dut_ = renderBoard(board_, pose, camera_);
  int intermediate = 0;
  for (int v = 0; v < dut_.rows; ++v) {
    for (int u = 0; u < dut_.cols; ++u) {
      const int g = dut_.at<uint8_t>(v, u);
      if (g != 30 && g != 120 && g != 220) ++intermediate;
    }
  }
  EXPECT_GT(intermediate, 500);
}

TEST_F(BoardImageTest, BoardBehindTheCameraIsNotDrawn) {
  Pose pose = boardPoseFacing(board_, 0.3, {});
  pose.positionM.z() = -0.3;
  const cv::Mat dut_ = renderBoard(board_, pose, camera_);
  EXPECT_EQ(cv::countNonZero(dut_ != 120), 0);
}

}  // namespace
}  // namespace edgetrack::test
