// SPDX-License-Identifier: Apache-2.0
#include "tracker/pose_history.h"

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

Pose poseAt(double x, double angleRad) {
  Pose p;
  p.positionM = Eigen::Vector3d(x, 0.01, 0.3);
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(angleRad, Eigen::Vector3d::UnitY()));
  return p;
}

TEST(PoseHistoryTest, PredictsOneStepOfTheLastMotion) {
  PoseHistory h;
  EXPECT_TRUE(h.empty());
  h.add(poseAt(0.00, 0.0));
  // One pose: the prediction is that pose.
  EXPECT_NEAR((h.predict().positionM - poseAt(0.0, 0.0).positionM).norm(), 0, 1e-15);
  h.add(poseAt(0.01, 0.0));
  EXPECT_NEAR((h.predict().positionM - poseAt(0.02, 0.0).positionM).norm(), 0, 1e-12);
  // A turn about the target's own y while standing still: the next pose turns as far again.
  PoseHistory turn;
  turn.add(poseAt(0.0, 0.1));
  turn.add(poseAt(0.0, 0.2));
  EXPECT_NEAR(rotationAngleBetween(turn.predict().orientation, poseAt(0.0, 0.3).orientation), 0,
              1e-12);
}

TEST(PoseHistoryTest, ALossStartsAgainFromOnePoseButKeepsTheLast) {
  PoseHistory h;
  h.add(poseAt(0.00, 0.0));
  h.add(poseAt(0.01, 0.0));
  h.clear();
  EXPECT_TRUE(h.empty());
  EXPECT_NEAR(h.last().positionM.x(), 0.01, 1e-15);  // still there, as a prior
  h.add(poseAt(0.05, 0.0));
  // Not extrapolated from the pose before the loss.
  EXPECT_NEAR(h.predict().positionM.x(), 0.05, 1e-15);
}

}  // namespace
}  // namespace edgetrack
