// SPDX-License-Identifier: Apache-2.0
// Tests of the X-junction locator that bounds the board's full search.
#include "tracker/board_locator.h"

#include <numbers>

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "board_image.h"

namespace edgetrack {
namespace {

using test::boardPoseFacing;
using test::renderBoard;

constexpr double kDeg = std::numbers::pi / 180.0;

class BoardLocatorTest : public ::testing::Test {
 protected:
  void SetUp() override { camera_ = CameraModel::fromVerticalFov(1920, 1080, 60); }

  // The true inner corners of `pose`, in pixels.
  std::vector<cv::Point2f> corners(const Pose& pose) const {
    std::vector<cv::Point2f> out;
    for (int j = 0; j < board_.innerCornersY; ++j) {
      for (int i = 0; i < board_.innerCornersX; ++i) {
        const Eigen::Vector3d c =
            pose.isometry() * Eigen::Vector3d(i * board_.squareSizeM, j * board_.squareSizeM, 0);
        out.emplace_back(static_cast<float>(camera_.fx * c.x() / c.z() + camera_.cx),
                         static_cast<float>(camera_.fy * c.y() / c.z() + camera_.cy));
      }
    }
    return out;
  }

  // A cheap camera's frame: defocus, then Gaussian noise of `sigma` grey levels (fixed seed).
  static cv::Mat degrade(const cv::Mat& image, double sigma) {
    cv::Mat level;
    image.convertTo(level, CV_32F);
    cv::GaussianBlur(level, level, cv::Size(), 0.7, 0.7, cv::BORDER_REPLICATE);
    cv::Mat noise(level.size(), CV_32F);
    cv::theRNG().state = 12345;
    cv::randn(noise, 0.0, sigma);
    level += noise;
    cv::Mat out;
    level.convertTo(out, CV_8U);
    return out;
  }

  CameraModel camera_;
  const BoardSpec board_{9, 6, 0.005};  // the prototype's
};

TEST_F(BoardLocatorTest, FindsAFarNoisyBoardAndItsSpacing) {
  // 0.9 m: squares of 5.2 px, noise of 3 grey levels on a flat background, where OpenCV's
  // search of the whole frame runs for seconds.
  const Pose pose = boardPoseFacing(board_, 0.9, {20 * kDeg, 5 * kDeg, -5 * kDeg});
  const cv::Mat frame = degrade(renderBoard(board_, pose, camera_), 3.0);
  const std::vector<BoardRegion> regions = locateBoards(frame, 32, 3);
  ASSERT_EQ(regions.size(), 1u);
  const BoardRegion& r = regions[0];
  for (const cv::Point2f& c : corners(pose)) {
    EXPECT_TRUE(r.roi.contains(cv::Point(cvRound(c.x), cvRound(c.y)))) << c;
  }
  EXPECT_GE(r.junctions, 48);
  EXPECT_LE(r.junctions, 60);
  const double truth = camera_.fx * board_.squareSizeM / 0.9;
  EXPECT_NEAR(r.spacingPx, truth, 0.25 * truth);
  // The region is the board and its margin, not the frame.
  EXPECT_LT(r.roi.area(), 20 * 9 * 6 * truth * truth);
}

TEST_F(BoardLocatorTest, MeasuresTheForeshorteningOfATiltedBoard) {
  // Yawed 60 degrees: the steps along the board's x shrink to about half those along its y.
  const Pose pose = boardPoseFacing(board_, 0.3, {0, 0, 60 * kDeg});
  const std::vector<BoardRegion> regions = locateBoards(renderBoard(board_, pose, camera_), 32, 3);
  ASSERT_EQ(regions.size(), 1u);
  const double a = cv::norm(regions[0].step1);
  const double b = cv::norm(regions[0].step2);
  const double along = camera_.fx * board_.squareSizeM / 0.3;
  EXPECT_NEAR(std::min(a, b), 0.5 * along, 0.15 * along);
  EXPECT_NEAR(std::max(a, b), along, 0.15 * along);
  // Counter-clockwise in the image's (x right, y down) sense, as documented.
  EXPECT_GT(regions[0].step1[0] * regions[0].step2[1] - regions[0].step1[1] * regions[0].step2[0],
            0);
}

TEST_F(BoardLocatorTest, ReturnsTheBoardsStepsNotADiagonalOfAShearedBoard) {
  // Pitched 70 degrees near the frame's left edge: the squares are parallelograms whose short
  // diagonal (6 px) is the nearest neighbour of every junction, shorter than both sides.
  Pose pose = boardPoseFacing(board_, 0.3, {0, -70 * kDeg, 0});
  pose.positionM.x() -= 0.254;
  const std::vector<cv::Point2f> truth = corners(pose);
  const int centre = board_.innerCornersX * (board_.innerCornersY / 2) + board_.innerCornersX / 2;
  const cv::Point2f a = truth[centre + 1] - truth[centre];
  const cv::Point2f b = truth[centre + board_.innerCornersX] - truth[centre];
  const cv::Vec2d along(a.x, a.y);
  const cv::Vec2d down(b.x, b.y);
  ASSERT_LT(cv::norm(along + down), 0.5 * std::min(cv::norm(along), cv::norm(down)));
  const std::vector<BoardRegion> regions = locateBoards(renderBoard(board_, pose, camera_), 32, 3);
  ASSERT_EQ(regions.size(), 1u);
  // Each step is one of the board's two, either way round, to a tenth of its length.
  for (const cv::Vec2d& step : {regions[0].step1, regions[0].step2}) {
    double off = 1e9;
    for (const cv::Vec2d& t : {along, down}) {
      off = std::min({off, cv::norm(step - t) / cv::norm(t), cv::norm(step + t) / cv::norm(t)});
    }
    EXPECT_LT(off, 0.1) << step << " against " << along << " and " << down;
  }
  EXPECT_GT(regions[0].step1[0] * regions[0].step2[1] - regions[0].step1[1] * regions[0].step2[0],
            0);
}

TEST_F(BoardLocatorTest, FindsNoBoardInNoiseOrOnAFlatFrame) {
  cv::Mat flat(camera_.height, camera_.width, CV_8UC1, cv::Scalar(128));
  EXPECT_TRUE(locateBoards(flat, 32, 3).empty());
  EXPECT_TRUE(locateBoards(degrade(flat, 6.0), 32, 3).empty());
}

TEST_F(BoardLocatorTest, RefusesWhatIsNotAGrayFrame) {
  EXPECT_TRUE(locateBoards(cv::Mat(), 32, 3).empty());
  EXPECT_TRUE(locateBoards(cv::Mat(100, 100, CV_8UC3, cv::Scalar(0, 0, 0)), 32, 3).empty());
  EXPECT_TRUE(locateBoards(cv::Mat(5, 5, CV_8UC1, cv::Scalar(0)), 32, 3).empty());
}

}  // namespace
}  // namespace edgetrack
