// SPDX-License-Identifier: Apache-2.0
// The test bed's Cramer-Rao bound: no tracker beats it, ours stays within a small factor of it.
#include "testbed/pose_bound.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "testbed/preset.h"
#include "testbed/sweep_report.h"
#include "testbed/sweep_runner.h"

namespace edgetrack::testbed {
namespace {

constexpr const char* kPreset = R"(
name = "bound"
description = "0.7 m, realistic, the frame's edge and centre"
profile = "realistic"
fast_check = false
solve_timeout_s = 5
[[sweep]]
vary = "distance"
from = 0.7
to = 0.7
steps = 1
positions = [6, 6]
)";

struct Scatter {
  double rangeMse = 0;  // mm^2, around the truth
  double boundRange = 0;
  double boundX = 0;
  int found = 0;
};

// The same frame under `seeds` draws of sensor noise, through the sweep's own worker.
Scatter scatter(SampleWorker& worker, Sample sample, int seeds) {
  Scatter out;
  for (int k = 0; k < seeds; ++k) {
    sample.seed = 5000 + k;
    const SampleResult r = worker.run(sample);
    EXPECT_TRUE(r.boundValid);
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> c(r.positionBound);
    const PositionBoundMm b = positionBoundMm(c, sample.truth.positionM);
    out.boundRange = b.range;  // the same for every seed: the noise-free frame's
    out.boundX = b.x;
    if (r.status != SampleStatus::kFound) continue;
    const SampleError e = sampleError(sample, r);
    out.rangeMse += e.rangeMm * e.rangeMm;
    ++out.found;
  }
  if (out.found > 0) out.rangeMse /= out.found;
  return out;
}

// The sweep's own worker on kPreset: 36 places at 0.7 m, realistic.
class PoseBoundTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    auto preset = parsePreset(kPreset, "bound", &error);
    ASSERT_TRUE(preset) << error;
    worker = SampleWorker::create(*preset, &error);
    ASSERT_TRUE(worker) << error;
    samples = expandPreset(*preset, worker->camera(), worker->board());
    ASSERT_EQ(samples.size(), 36u);
  }

  std::unique_ptr<SampleWorker> worker;
  std::vector<Sample> samples;
};

TEST_F(PoseBoundTest, TrackerErrorsLieAboveTheBoundAndWithinThreeTimesIt) {
  // 0.7 m under the realistic profile, where the x target is missed: at the frame's right edge
  // (sample 11) and near its centre (sample 14). The tracker is unbiased to well under its
  // scatter here, so its mean squared range error over 40 noise draws must be at least the
  // bound's variance (40 draws: the ratio of a variance to its estimate is within 0.5-1.6 at
  // 99.8 %); the test bed measured it 1.9-2.3 times the bound in RMS, so 3 times catches a
  // bound that claims too much.
  for (int index : {11, 14}) {
    const Scatter s = scatter(*worker, samples[index], 40);
    ASSERT_EQ(s.found, 40) << index;
    const double rms = std::sqrt(s.rangeMse);
    EXPECT_GT(s.boundRange, 0.05) << index;
    EXPECT_GE(rms, 0.5 * s.boundRange) << index;  // sqrt(0.5 x 0.5) of ...: below it is impossible
    EXPECT_LE(rms, 3.0 * s.boundRange) << index;
    EXPECT_GT(s.boundX, 0) << index;
  }
}

TEST_F(PoseBoundTest, TheEstimatorThatAttainsItRecoversAKnownOffset) {
  // The bound's own scale, checked without our tracker: frames rendered 0.05 mm right of and
  // 0.4 mm beyond the truth, under 40 draws of noise, through the linearised maximum-likelihood
  // step from the truth (PoseBound::step). Its mean must be the offset (a wrong pixel Jacobian
  // or a wrong lens model scales it) and its scatter the bound (a wrong noise model changes it).
  for (int index : {11, 14}) {
    Sample truth = samples[index];
    ASSERT_EQ(worker->render(truth), 0);
    const std::vector<float> mean = worker->expectedImage();
    const std::vector<double> variance = worker->varianceImage();
    const Eigen::Vector3d offset(0.05e-3, 0, 0.4e-3);
    Sample moved = truth;
    moved.truth.positionM += offset;
    constexpr int kDraws = 40;
    Eigen::Matrix<double, 6, 1> sum = Eigen::Matrix<double, 6, 1>::Zero();
    std::vector<Eigen::Matrix<double, 6, 1>> steps;
    PoseBound b;
    for (int k = 0; k < kDraws; ++k) {
      moved.seed = 7000 + k;
      ASSERT_EQ(worker->render(moved), 0);
      b = boardPoseBound(mean.data(), variance.data(), worker->camera(),
                         worker->scene().targets[0].board, truth.truth, worker->image().data());
      ASSERT_TRUE(b.valid);
      steps.push_back(b.step);
      sum += b.step;
    }
    const Eigen::Matrix<double, 6, 1> m = sum / kDraws;
    for (int a : {0, 2}) {
      double var = 0;
      for (const auto& st : steps) var += (st[a] - m[a]) * (st[a] - m[a]);
      var /= kDraws - 1;
      const double sigma = std::sqrt(b.covariance(a, a));
      // The mean within 4 standard errors; the scatter's variance within 0.5-1.7 of the bound's.
      EXPECT_NEAR(m[a], offset[a], 4 * sigma / std::sqrt(kDraws)) << index << " axis " << a;
      EXPECT_GT(var / (sigma * sigma), 0.5) << index << " axis " << a;
      EXPECT_LT(var / (sigma * sigma), 1.7) << index << " axis " << a;
    }
  }
}

TEST(PoseBoundScaleTest, NoiseVarianceScalesTheBoundExactly) {
  // With read noise only, every pixel's variance is sigma^2 + 1/12: the bound's covariance
  // scales with it, exactly.
  std::string error;
  auto preset = parsePreset(kPreset, "bound", &error);
  ASSERT_TRUE(preset) << error;
  preset->realism.sensor.fullWellElectrons = 0;
  preset->realism.sensor.readNoiseSigma = 1;
  auto w1 = SampleWorker::create(*preset, &error);
  ASSERT_TRUE(w1) << error;
  preset->realism.sensor.readNoiseSigma = 3;
  auto w3 = SampleWorker::create(*preset, &error);
  ASSERT_TRUE(w3) << error;
  const auto samples = expandPreset(*preset, w1->camera(), w1->board());
  const SampleResult a = w1->run(samples[14]);
  const SampleResult b = w3->run(samples[14]);
  ASSERT_TRUE(a.boundValid && b.boundValid);
  const double ratio = (9 + 1.0 / 12) / (1 + 1.0 / 12);
  for (int i = 0; i < 9; ++i) {
    EXPECT_NEAR(b.positionBound[i], ratio * a.positionBound[i],
                1e-9 * std::abs(a.positionBound[i]) + 1e-18)
        << i;
  }
}

TEST_F(PoseBoundTest, ANearerBoardIsBoundMoreTightly) {
  // Range error from the board's apparent size goes as distance^2 / size^... roughly d^3 for a
  // fixed board: halving the distance must tighten the range bound by well over 4 times.
  Sample far = samples[14];
  Sample near = far;
  near.truth.positionM *= 0.5;
  const SampleResult a = worker->run(far);
  const SampleResult b = worker->run(near);
  ASSERT_TRUE(a.boundValid && b.boundValid);
  const auto range = [](const SampleResult& r, const Sample& s) {
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> c(r.positionBound);
    return positionBoundMm(c, s.truth.positionM).range;
  };
  EXPECT_GT(range(a, far) / range(b, near), 4.0);
  EXPECT_LT(range(a, far) / range(b, near), 16.0);
}

}  // namespace
}  // namespace edgetrack::testbed
