// SPDX-License-Identifier: Apache-2.0
// Tests of camera intrinsics defaults and validation.
#include "common/camera_model.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

TEST(CameraModelTest, PrototypeDefaultFromVerticalFov) {
  const CameraModel dut_ = CameraModel::fromVerticalFov(1920, 1080, 60.0);
  EXPECT_NEAR(dut_.fy, 540.0 / std::tan(M_PI / 6), 1e-9);
  EXPECT_DOUBLE_EQ(dut_.fx, dut_.fy);
  EXPECT_DOUBLE_EQ(dut_.cx, 959.5);
  EXPECT_DOUBLE_EQ(dut_.cy, 539.5);
  EXPECT_EQ(dut_.validate(), "");
  EXPECT_FALSE(dut_.hasDistortion());
}

TEST(CameraModelTest, ValidateNamesTheBadField) {
  CameraModel dut_ = CameraModel::fromVerticalFov(640, 480, 60.0);
  dut_.fx = -1;
  EXPECT_NE(dut_.validate().find("fx"), std::string::npos);
  dut_.fx = 500;
  dut_.fy = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(dut_.validate().find("fy"), std::string::npos);
  dut_.fy = 500;
  dut_.cx = 700;
  EXPECT_NE(dut_.validate().find("cx"), std::string::npos);
  dut_.cx = 319.5;
  dut_.distortion[2] = std::numeric_limits<double>::infinity();
  EXPECT_NE(dut_.validate().find("distortion"), std::string::npos);
  dut_.distortion[2] = 0.001;
  EXPECT_EQ(dut_.validate(), "");
  EXPECT_TRUE(dut_.hasDistortion());
  dut_.width = 0;
  EXPECT_NE(dut_.validate().find("image_width"), std::string::npos);
}

}  // namespace
}  // namespace edgetrack
