// SPDX-License-Identifier: Apache-2.0
// Tests of the sensor model: noise statistics, blur, exposure and contrast, determinism.
#include "sim_source/sensor_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <vector>

namespace edgetrack {
namespace {

constexpr int kW = 640;
constexpr int kH = 480;

std::vector<uint8_t> flat(uint8_t value) { return std::vector<uint8_t>(kW * kH, value); }

void stats(const std::vector<uint8_t>& image, double& mean, double& sigma) {
  double s = 0, s2 = 0;
  for (uint8_t p : image) {
    s += p;
    s2 += double(p) * p;
  }
  mean = s / image.size();
  sigma = std::sqrt(s2 / image.size() - mean * mean);
}

class SensorModelTest : public ::testing::Test {
 protected:
  SensorModel dut_;
};

TEST_F(SensorModelTest, InactiveEffectsLeaveTheFrameUntouched) {
  auto image = flat(77);
  image[5] = 200;
  const auto before = image;
  SensorEffects e;
  EXPECT_FALSE(e.active());
  EXPECT_EQ(dut_.apply(e, 1, image.data(), kW, kH, kW), 0);
  EXPECT_EQ(image, before);
}

TEST_F(SensorModelTest, ReadNoiseHasItsSigmaAndNoBias) {
  auto image = flat(128);
  SensorEffects e;
  e.readNoiseSigma = 2.0;
  ASSERT_EQ(dut_.apply(e, 1, image.data(), kW, kH, kW), 0);
  double mean, sigma;
  stats(image, mean, sigma);
  EXPECT_NEAR(mean, 128.0, 0.02);
  // Rounding to integers adds 1/12 grey^2 of variance.
  EXPECT_NEAR(sigma, std::sqrt(4.0 + 1.0 / 12), 0.02);
}

TEST_F(SensorModelTest, ShotNoiseVarianceIsTheSignalInElectrons) {
  SensorEffects e;
  e.fullWellElectrons = 4000;
  for (uint8_t level : {50, 200}) {
    auto image = flat(level);
    ASSERT_EQ(dut_.apply(e, 3, image.data(), kW, kH, kW), 0);
    double mean, sigma;
    stats(image, mean, sigma);
    const double expected = std::sqrt(level * 255.0 / 4000 + 1.0 / 12);
    EXPECT_NEAR(sigma, expected, 0.03 * expected) << int(level);
  }
}

TEST_F(SensorModelTest, NoiseIsFixedBySeed) {
  SensorEffects e;
  e.readNoiseSigma = 3;
  auto a = flat(100), b = flat(100), c = flat(100);
  dut_.apply(e, 9, a.data(), kW, kH, kW);
  dut_.apply(e, 9, b.data(), kW, kH, kW);
  dut_.apply(e, 10, c.data(), kW, kH, kW);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST_F(SensorModelTest, DefocusSoftensAnEdgeWithoutMovingIt) {
  std::vector<uint8_t> image(kW * kH);
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u) image[v * kW + u] = u < 320 ? 40 : 220;
  }
  SensorEffects e;
  e.defocusSigmaPx = 1.5;
  ASSERT_EQ(dut_.apply(e, 1, image.data(), kW, kH, kW), 0);
  const uint8_t* row = &image[240 * kW];
  EXPECT_GT(row[318], 45);
  EXPECT_LT(row[321], 215);
  // The edge (between pixels 319 and 320) stays put: the 50 % crossing is there.
  double sum = 0;
  for (int u = 310; u < 330; ++u) sum += (row[u] - 40.0) / 180.0;
  EXPECT_NEAR(329 + 0.5 - sum, 319.5, 0.05);
}

TEST_F(SensorModelTest, MotionBlurSpreadsAlongItsDirectionOnly) {
  auto image = flat(0);
  image[240 * kW + 320] = 255;
  SensorEffects e;
  e.motionBlurPx = 8;
  e.motionBlurAngleDeg = 0;
  ASSERT_EQ(dut_.apply(e, 1, image.data(), kW, kH, kW), 0);
  EXPECT_GT(image[240 * kW + 323], 10);
  EXPECT_GT(image[240 * kW + 317], 10);
  EXPECT_EQ(image[236 * kW + 320], 0);
  EXPECT_EQ(image[244 * kW + 320], 0);
}

TEST_F(SensorModelTest, ExposureAndContrastScaleAboutMidGrey) {
  auto image = flat(100);
  SensorEffects e;
  e.exposure = 1.2;
  e.contrast = 0.5;
  ASSERT_EQ(dut_.apply(e, 1, image.data(), kW, kH, kW), 0);
  const double expected = 255 * (0.5 + 0.5 * (1.2 * 100 / 255.0 - 0.5));
  EXPECT_EQ(image[0], static_cast<uint8_t>(std::lround(expected)));
}

TEST_F(SensorModelTest, ExpectedIsTheMeanAndVarianceOfApply) {
  // A blurred, toned, noisy edge, read 400 times: expected() must be what the reads average to
  // and scatter by, pixel for pixel (the test bed's Cramer-Rao bound stands on both).
  constexpr int w = 48, h = 32, reads = 400;
  std::vector<uint8_t> scene(w * h);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) scene[v * w + u] = u + v / 3 < 30 ? 30 : 220;
  }
  SensorEffects e;
  e.readNoiseSigma = 2;
  e.fullWellElectrons = 4000;
  e.defocusSigmaPx = 0.8;
  e.motionBlurPx = 1.5;
  e.motionBlurAngleDeg = 30;
  e.exposure = 0.9;
  e.contrast = 0.85;
  std::vector<float> mean(w * h);
  std::vector<double> variance(w * h);
  const auto before = scene;
  ASSERT_EQ(dut_.expected(e, scene.data(), w, h, w, mean.data(), variance.data()), 0);
  EXPECT_EQ(scene, before);
  std::vector<double> sum(w * h, 0.0), sum2(w * h, 0.0);
  for (int k = 0; k < reads; ++k) {
    auto image = scene;
    ASSERT_EQ(dut_.apply(e, 100 + k, image.data(), w, h, w), 0);
    for (int i = 0; i < w * h; ++i) {
      sum[i] += image[i];
      sum2[i] += double(image[i]) * image[i];
    }
  }
  double chi2 = 0, varRatio = 0, spanLo = 255, spanHi = 0;
  for (int i = 0; i < w * h; ++i) {
    const double m = sum[i] / reads;
    const double var = sum2[i] / reads - m * m;
    chi2 += (m - mean[i]) * (m - mean[i]) / (variance[i] / reads);
    varRatio += var / variance[i];
    spanLo = std::min<double>(spanLo, mean[i]);
    spanHi = std::max<double>(spanHi, mean[i]);
  }
  // Toned: 30 and 220 of 255 become ~0.5 + 0.85 (0.9 x - 0.5) of it.
  EXPECT_NEAR(spanLo, 255 * (0.5 + 0.85 * (0.9 * 30 / 255 - 0.5)), 0.5);
  EXPECT_NEAR(spanHi, 255 * (0.5 + 0.85 * (0.9 * 220 / 255 - 0.5)), 0.5);
  EXPECT_NEAR(chi2 / (w * h), 1.0, 0.15);  // the means' error in units of their own scatter
  EXPECT_NEAR(varRatio / (w * h), 1.0, 0.05);
  // No noise: the variance is the rounding's alone.
  e.readNoiseSigma = 0;
  e.fullWellElectrons = 0;
  ASSERT_EQ(dut_.expected(e, scene.data(), w, h, w, mean.data(), variance.data()), 0);
  EXPECT_DOUBLE_EQ(variance[0], 1.0 / 12);
  EXPECT_EQ(dut_.expected(e, scene.data(), w, h, w, nullptr, variance.data()), -EINVAL);
}

TEST_F(SensorModelTest, BadEffectsAndArgumentsAreRefused) {
  SensorEffects e;
  e.readNoiseSigma = -1;
  EXPECT_NE(e.validate().find("read_noise_sigma"), std::string::npos);
  auto image = flat(1);
  EXPECT_EQ(dut_.apply(e, 1, image.data(), kW, kH, kW), -EINVAL);
  e = SensorEffects{};
  e.exposure = 0;
  EXPECT_NE(e.validate().find("exposure"), std::string::npos);
  e = SensorEffects{};
  e.readNoiseSigma = 1;
  EXPECT_EQ(dut_.apply(e, 1, nullptr, kW, kH, kW), -EINVAL);
  EXPECT_EQ(dut_.apply(e, 1, image.data(), kW, kH, kW - 1), -EINVAL);
}

}  // namespace
}  // namespace edgetrack
