// SPDX-License-Identifier: Apache-2.0
// Single test-bed samples that once went wrong, rendered exactly as their sweep renders them.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "testbed/preset.h"
#include "testbed/sweep_runner.h"
#include "tracker/board_locator.h"
#include "tracker/distortion.h"

namespace edgetrack::testbed {
namespace {

// The board's two grid steps at its centre, in the image, from the truth.
void trueSteps(const Sample& s, const CameraModel& camera, const BoardSpec& board, cv::Vec2d& along,
               cv::Vec2d& down) {
  const auto px = [&](int i, int j) {
    const Eigen::Vector3d p =
        s.truth.isometry() * Eigen::Vector3d(i * board.squareSizeM, j * board.squareSizeM, 0);
    return distortToPixel(camera, p.head<2>() / p.z());
  };
  const int i = board.innerCornersX / 2, j = board.innerCornersY / 2;
  const Eigen::Vector2d a = px(i + 1, j) - px(i, j), b = px(i, j + 1) - px(i, j);
  along = cv::Vec2d(a.x(), a.y());
  down = cv::Vec2d(b.x(), b.y());
}

TEST(HardSampleTest, LocatorKeepsNearlyEqualStepsApart) {
  // distance-far, realistic, sample 797: 0.93 m in the frame's top-right corner, steps of ~3.8
  // and ~4.3 px, so some junctions' nearest neighbour lies along one step and some along the
  // other. Per-component means over all of them blended the two into (2.5, 0.8), along
  // neither: the region's search failed, and OpenCV's whole-frame search gave corners 12 mm
  // off that the grid refiner could not fit.
  std::string error;
  auto preset = builtinPreset("distance-far", &error);
  ASSERT_TRUE(preset) << error;
  preset->realism = realismProfile("realistic");
  preset->profile = "realistic";
  auto worker = SampleWorker::create(*preset, &error);
  ASSERT_NE(worker, nullptr) << error;
  const auto samples = expandPreset(*preset, worker->camera(), worker->board());
  ASSERT_GT(samples.size(), 797u);
  const Sample& s = samples[797];
  ASSERT_EQ(worker->render(s), 0) << worker->lastError();
  const CameraModel& camera = worker->camera();
  const cv::Mat gray(camera.height, camera.width, CV_8UC1,
                     const_cast<uint8_t*>(worker->image().data()));
  const BoardSpec& board = worker->board();
  const std::vector<BoardRegion> regions = locateBoards(gray, board.cornerCount() * 3 / 5, 3);
  ASSERT_EQ(regions.size(), 1u);
  cv::Vec2d along, down;
  trueSteps(s, camera, board, along, down);
  for (const cv::Vec2d& step : {regions[0].step1, regions[0].step2}) {
    double off = 1e9;
    for (const cv::Vec2d& t : {along, down}) {
      off = std::min({off, cv::norm(step - t) / cv::norm(t), cv::norm(step + t) / cv::norm(t)});
    }
    EXPECT_LT(off, 0.25) << step << " against " << along << " and " << down;
  }
}

}  // namespace
}  // namespace edgetrack::testbed
