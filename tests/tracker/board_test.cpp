// SPDX-License-Identifier: Apache-2.0
// Tests of board specification parsing, validation and object points.
#include "tracker/board.h"

#include <limits>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

TEST(BoardSpecTest, ParsesInnerCornersAndSquareSize) {
  std::string error;
  const auto dut_ = BoardSpec::parse("9x6:0.005", &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->innerCornersX, 9);
  EXPECT_EQ(dut_->innerCornersY, 6);
  EXPECT_DOUBLE_EQ(dut_->squareSizeM, 0.005);
  EXPECT_EQ(dut_->cornerCount(), 54);
}

TEST(BoardSpecTest, NormalisesSoThatXIsTheLongerSide) {
  std::string error;
  const auto dut_ = BoardSpec::parse("6x9:0.02", &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->innerCornersX, 9);
  EXPECT_EQ(dut_->innerCornersY, 6);
}

TEST(BoardSpecTest, RefusesMalformedText) {
  for (const char* text : {"", "9x6", "9x6:", "9:0.005", "x6:0.005", "9x:0.005", "9x6:0.005m",
                           "9.5x6:0.005", " 9x6:0.005", "9x6:abc", "9*6:0.005"}) {
    std::string error;
    EXPECT_FALSE(BoardSpec::parse(text, &error).has_value()) << text;
    EXPECT_NE(error.find("board '"), std::string::npos) << text << ": " << error;
  }
}

TEST(BoardSpecTest, RefusesBadSquareSizes) {
  for (const char* text : {"9x6:0", "9x6:-0.005", "9x6:nan", "9x6:inf"}) {
    std::string error;
    EXPECT_FALSE(BoardSpec::parse(text, &error).has_value()) << text;
    EXPECT_NE(error.find("square size"), std::string::npos) << text << ": " << error;
  }
  BoardSpec dut_{9, 6, std::numeric_limits<double>::quiet_NaN()};
  EXPECT_NE(dut_.validate(), "");
  dut_.squareSizeM = std::numeric_limits<double>::infinity();
  EXPECT_NE(dut_.validate(), "");
}

TEST(BoardSpecTest, RefusesTooFewCorners) {
  EXPECT_EQ(BoardSpec({3, 2, 0.01}).validate(), "");
  const BoardSpec dut_{2, 1, 0.01};
  EXPECT_NE(dut_.validate().find("at least 3x2"), std::string::npos) << dut_.validate();
  EXPECT_NE(BoardSpec({4, 1, 0.01}).validate().find("at least 3x2"), std::string::npos);
  EXPECT_FALSE(BoardSpec::parse("1x4:0.01", nullptr).has_value());
}

TEST(BoardSpecTest, RefusesUnnormalisedSpec) {
  const BoardSpec dut_{6, 9, 0.01};
  EXPECT_NE(dut_.validate().find("longer side"), std::string::npos) << dut_.validate();
}

TEST(BoardSpecTest, RefusesSymmetricBoardsAndSaysWhy) {
  // 8x6 inner corners = 9x7 squares, both odd.
  const BoardSpec dut_{8, 6, 0.01};
  const std::string e = dut_.validate();
  EXPECT_NE(e.find("a board with 9x7 squares"), std::string::npos) << e;
  EXPECT_NE(e.find("looks the same rotated by 180 degrees"), std::string::npos) << e;
  EXPECT_NE(e.find("origin would be ambiguous"), std::string::npos) << e;
  EXPECT_NE(e.find("one even and one odd number of squares, e.g. 10x7"), std::string::npos) << e;
  // Both even squares (9x7 inner corners = 10x8 squares), and a square board.
  EXPECT_NE(BoardSpec({9, 7, 0.01}).validate().find("180 degrees"), std::string::npos);
  EXPECT_NE(BoardSpec({6, 6, 0.01}).validate().find("180 degrees"), std::string::npos);
  std::string error;
  EXPECT_FALSE(BoardSpec::parse("8x6:0.01", &error).has_value());
  EXPECT_NE(error.find("180 degrees"), std::string::npos) << error;
  // One even, one odd: fine.
  EXPECT_EQ(BoardSpec({9, 6, 0.01}).validate(), "");
  EXPECT_EQ(BoardSpec({8, 5, 0.01}).validate(), "");
}

TEST(BoardSpecTest, ObjectPointsAreInnerCornersIFastest) {
  const BoardSpec board{4, 3, 0.02};
  const auto dut_ = board.objectPoints();
  ASSERT_EQ(dut_.size(), 12u);
  EXPECT_FLOAT_EQ(dut_[0].x, 0.0f);
  EXPECT_FLOAT_EQ(dut_[0].y, 0.0f);
  EXPECT_FLOAT_EQ(dut_[1].x, 0.02f);  // i = 1, j = 0
  EXPECT_FLOAT_EQ(dut_[1].y, 0.0f);
  EXPECT_FLOAT_EQ(dut_[4].x, 0.0f);  // i = 0, j = 1
  EXPECT_FLOAT_EQ(dut_[4].y, 0.02f);
  EXPECT_FLOAT_EQ(dut_[11].x, 0.06f);
  EXPECT_FLOAT_EQ(dut_[11].y, 0.04f);
  for (const auto& p : dut_) EXPECT_EQ(p.z, 0.0f);
}

}  // namespace
}  // namespace edgetrack
