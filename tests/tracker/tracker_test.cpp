// SPDX-License-Identifier: Apache-2.0
// Tests of the frame-level tracker: pixel formats, strides, calibration checks, target lists.
#include "tracker/tracker.h"

#include <cerrno>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "board_image.h"
#include "tracker/checkerboard_tracker.h"

namespace edgetrack {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

class TrackerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::vector<std::unique_ptr<TargetTracker>> targets;
    targets.push_back(CheckerboardTracker::create(3, board_, {}, nullptr));
    targets.push_back(CheckerboardTracker::create(4, otherBoard_, {}, nullptr));
    std::string error;
    dut_ = Tracker::create(camera_, std::move(targets), &error);
    ASSERT_NE(dut_, nullptr) << error;
    truth_ = test::boardPoseFacing(board_, 0.2, {10 * kDeg, 15 * kDeg, -10 * kDeg});
    gray_ = test::renderBoard(board_, truth_, camera_);
  }

  FrameView view(const cv::Mat& image, PixelFormat format) const {
    FrameView v;
    v.data = image.data;
    v.width = image.cols * image.channels() / bytesPerPixel(format);
    v.height = image.rows;
    v.strideBytes = static_cast<int>(image.step[0]);
    v.sizeBytes = image.step[0] * static_cast<std::size_t>(image.rows);
    v.format = format;
    return v;
  }

  void expectBoardFound(const TrackResult& out) const {
    ASSERT_EQ(out.count, 2u);
    EXPECT_EQ(out.targets[0].targetId, 3);
    EXPECT_TRUE(out.targets[0].found);
    EXPECT_LT((out.targets[0].pose.positionM - truth_.positionM).norm(), 0.5e-3);
    EXPECT_LT(rotationAngleBetween(out.targets[0].pose.orientation, truth_.orientation),
              0.1 * kDeg);
    EXPECT_EQ(out.targets[1].targetId, 4);
    EXPECT_FALSE(out.targets[1].found);  // the other board is not in the image
  }

  const BoardSpec board_{9, 6, 0.005};
  const BoardSpec otherBoard_{7, 4, 0.01};
  const CameraModel camera_ = CameraModel::fromVerticalFov(1280, 720, 60.0);
  std::unique_ptr<Tracker> dut_;
  Pose truth_;
  cv::Mat gray_;
};

TEST_F(TrackerTest, CreateRefusesBadConfigurations) {
  std::string error;
  CameraModel badCamera = camera_;
  badCamera.fx = 0;
  std::vector<std::unique_ptr<TargetTracker>> targets;
  targets.push_back(CheckerboardTracker::create(1, board_, {}, nullptr));
  EXPECT_EQ(Tracker::create(badCamera, std::move(targets), &error), nullptr);
  EXPECT_NE(error.find("fx"), std::string::npos) << error;

  EXPECT_EQ(Tracker::create(camera_, {}, &error), nullptr);
  EXPECT_NE(error.find("no targets"), std::string::npos) << error;

  targets.clear();
  for (uint16_t id = 0; id <= kMaxTargets; ++id)
    targets.push_back(CheckerboardTracker::create(id, board_, {}, nullptr));
  EXPECT_EQ(Tracker::create(camera_, std::move(targets), &error), nullptr);
  EXPECT_NE(error.find("at most 16"), std::string::npos) << error;

  targets.clear();
  targets.push_back(CheckerboardTracker::create(5, board_, {}, nullptr));
  targets.push_back(CheckerboardTracker::create(5, otherBoard_, {}, nullptr));
  EXPECT_EQ(Tracker::create(camera_, std::move(targets), &error), nullptr);
  EXPECT_NE(error.find("twice"), std::string::npos) << error;

  targets.clear();
  targets.push_back(nullptr);
  EXPECT_EQ(Tracker::create(camera_, std::move(targets), &error), nullptr);
  EXPECT_NE(error.find("null"), std::string::npos) << error;
}

TEST_F(TrackerTest, TracksGray8) {
  TrackResult out;
  EXPECT_EQ(dut_->process(view(gray_, PixelFormat::kGray8), out), 0);
  expectBoardFound(out);
}

TEST_F(TrackerTest, HonoursStrideOfPaddedGray8) {
  // Rows padded by 100 bytes of a value that would break detection if read as pixels.
  cv::Mat padded(gray_.rows, gray_.cols + 100, CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < padded.rows; v += 2) padded.row(v).colRange(gray_.cols, padded.cols) = 255;
  gray_.copyTo(padded.colRange(0, gray_.cols));
  FrameView v = view(padded, PixelFormat::kGray8);
  v.width = gray_.cols;
  TrackResult out;
  EXPECT_EQ(dut_->process(v, out), 0);
  expectBoardFound(out);
}

TEST_F(TrackerTest, TracksRgb8) {
  cv::Mat rgb;
  cv::cvtColor(gray_, rgb, cv::COLOR_GRAY2RGB);
  TrackResult out;
  EXPECT_EQ(dut_->process(view(rgb, PixelFormat::kRgb8), out), 0);
  expectBoardFound(out);
}

TEST_F(TrackerTest, TracksPaddedRgb8) {
  cv::Mat rgb;
  cv::cvtColor(gray_, rgb, cv::COLOR_GRAY2RGB);
  cv::Mat padded(rgb.rows, rgb.cols + 8, CV_8UC3, cv::Scalar(255, 0, 255));
  rgb.copyTo(padded.colRange(0, rgb.cols));
  FrameView v = view(padded, PixelFormat::kRgb8);
  v.width = rgb.cols;
  TrackResult out;
  EXPECT_EQ(dut_->process(v, out), 0);
  expectBoardFound(out);
}

TEST_F(TrackerTest, TracksYuyvLuma) {
  cv::Mat yuyv(gray_.rows, gray_.cols, CV_8UC2);
  for (int v = 0; v < gray_.rows; ++v) {
    for (int u = 0; u < gray_.cols; ++u) {
      yuyv.at<cv::Vec2b>(v, u) = {gray_.at<uint8_t>(v, u), static_cast<uint8_t>(u % 2 ? 90 : 160)};
    }
  }
  FrameView v = view(yuyv, PixelFormat::kYuyv);
  TrackResult out;
  EXPECT_EQ(dut_->process(v, out), 0);
  expectBoardFound(out);
}

TEST_F(TrackerTest, RefusesMjpegForNow) {
  const std::vector<uint8_t> jpeg(1000, 0);
  FrameView v;
  v.data = jpeg.data();
  v.sizeBytes = jpeg.size();
  v.width = camera_.width;
  v.height = camera_.height;
  v.format = PixelFormat::kMjpeg;
  TrackResult out;
  EXPECT_EQ(dut_->process(v, out), -ENOTSUP);
  ASSERT_EQ(out.count, 2u);
  EXPECT_FALSE(out.targets[0].found);
  EXPECT_FALSE(out.targets[1].found);
}

TEST_F(TrackerTest, FlagsCalibrationMismatchInsteadOfAWrongPose) {
  const CameraModel bigger = CameraModel::fromVerticalFov(1920, 1080, 60.0);
  const cv::Mat image = test::renderBoard(board_, truth_, bigger);
  TrackResult out;
  EXPECT_EQ(dut_->process(view(image, PixelFormat::kGray8), out), -EDOM);
  ASSERT_EQ(out.count, 2u);
  for (uint32_t i = 0; i < out.count; ++i) {
    EXPECT_FALSE(out.targets[i].found);
    EXPECT_NE(out.targets[i].flags & obsflags::kCalibrationMismatch, 0u);
  }
  EXPECT_EQ(out.targets[0].targetId, 3);
}

TEST_F(TrackerTest, RefusesInvalidViews) {
  TrackResult out;
  FrameView v = view(gray_, PixelFormat::kGray8);
  v.data = nullptr;
  EXPECT_EQ(dut_->process(v, out), -EINVAL);
  v = view(gray_, PixelFormat::kGray8);
  v.strideBytes = gray_.cols - 1;
  EXPECT_EQ(dut_->process(v, out), -EINVAL);
  v = view(gray_, PixelFormat::kGray8);
  v.sizeBytes -= 1;  // last row short
  EXPECT_EQ(dut_->process(v, out), -EINVAL);
  EXPECT_EQ(out.count, 2u);
  EXPECT_FALSE(out.targets[0].found);
  // A corrupt view is not a calibration mismatch.
  EXPECT_EQ(out.targets[0].flags & obsflags::kCalibrationMismatch, 0u);
}

TEST_F(TrackerTest, ResultsRefreshEveryFrame) {
  TrackResult out;
  ASSERT_EQ(dut_->process(view(gray_, PixelFormat::kGray8), out), 0);
  ASSERT_TRUE(out.targets[0].found);
  const cv::Mat empty(gray_.size(), CV_8UC1, cv::Scalar(120));
  ASSERT_EQ(dut_->process(view(empty, PixelFormat::kGray8), out), 0);
  EXPECT_FALSE(out.targets[0].found);
  EXPECT_EQ(out.targets[0].flags & obsflags::kFound, 0u);
}

}  // namespace
}  // namespace edgetrack
