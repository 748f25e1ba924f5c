// SPDX-License-Identifier: Apache-2.0
// Tests of tag bundles (makeTagBundleTracker): a tagged cube and a plate, on exact images.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "tag_image.h"
#include "tracker/apriltag.h"

namespace edgetrack {
namespace {

using test::layoutScene;
using test::renderTags;

constexpr double kDeg = std::numbers::pi / 180;

double angleErrorDeg(const Pose& a, const Pose& b) {
  return rotationAngleBetween(a.orientation, b.orientation) / kDeg;
}

class TagBundleTest : public ::testing::Test {
 protected:
  void make(const TagLayout& layout, AprilTagOptions options = {}) {
    std::string error;
    detector_ = AprilTagDetector::create(options, &error);
    ASSERT_NE(detector_, nullptr) << error;
    dut_ = makeTagBundleTracker(5, detector_, layout, &error);
    ASSERT_NE(dut_, nullptr) << error;
  }
  TargetObservation run(const TagLayout& rendered, const Pose& pose) {
    TargetObservation o;
    dut_->process(renderTags(layoutScene(rendered, pose), camera_), camera_, o);
    return o;
  }
  static Pose cubePose(double distanceM, const Eigen::Quaterniond& q) {
    Pose p;
    p.positionM = Eigen::Vector3d(0.01, -0.01, distanceM);
    p.orientation = q;
    return p;
  }

  CameraModel camera_ = CameraModel::fromVerticalFov(1920, 1080, 60);
  TagLayout cube_ = cubeLayout("cube", TagFamily::kTag36h11, 0.05, 0.04, 10);
  std::shared_ptr<AprilTagDetector> detector_;
  std::unique_ptr<TargetTracker> dut_;
};

TEST_F(TagBundleTest, FactoryRejectsBadLayoutsAndOtherFamilies) {
  std::string error;
  auto detector = AprilTagDetector::create({}, &error);
  ASSERT_NE(detector, nullptr);
  TagLayout empty;
  EXPECT_EQ(makeTagBundleTracker(1, detector, empty, &error), nullptr);
  EXPECT_NE(error.find("layout"), std::string::npos);
  TagLayout other = cube_;
  other.family = TagFamily::kTag25h9;
  EXPECT_EQ(makeTagBundleTracker(1, detector, other, &error), nullptr);
  EXPECT_NE(error.find("family"), std::string::npos);
  EXPECT_NE(makeTagBundleTracker(1, detector, cube_, &error), nullptr) << error;
}

// The cube seen with three faces, two, and one: the pose is the cube's, the ids the faces seen.
// (A face seen beyond 70 degrees is left out when two others are seen better: not tested here.)
TEST_F(TagBundleTest, CubePoseFromEveryVisibleFace) {
  AprilTagOptions o;
  o.trackingMode = false;
  make(cube_, o);
  struct Case {
    Eigen::Quaterniond q;
    int faces;
  };
  // Looking at a corner of the cube: three faces, each about 55 degrees from face-on.
  const Eigen::Quaterniond three =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(1, 1, 1).normalized(),
                                         Eigen::Vector3d(0.05, -0.03, -1).normalized());
  const Eigen::Quaterniond two(Eigen::AngleAxisd(0.75, Eigen::Vector3d::UnitY()));
  const Eigen::Quaterniond one(Eigen::AngleAxisd(0.15, Eigen::Vector3d::UnitX()));
  for (const Case& c : {Case{three, 3}, Case{two, 2}, Case{one, 1}}) {
    dut_->reset();
    const Pose truth = cubePose(0.5, c.q);
    const TargetObservation obs = run(cube_, truth);
    ASSERT_TRUE(obs.found) << c.faces;
    std::printf("%d faces: %.4f mm, %.4f deg, reprojection %.3f px\n", c.faces,
                1000 * (obs.pose.positionM - truth.positionM).norm(),
                angleErrorDeg(obs.pose, truth), obs.reprojectionErrorPx);
    EXPECT_EQ(obs.kind, TargetKind::kTagBundle);
    EXPECT_EQ(obs.tagCount, c.faces);
    EXPECT_EQ(obs.cornerCount, 4 * c.faces);
    // Four corners cannot say how wrong their pose is: no covariance from a single face.
    EXPECT_EQ(obs.covarianceValid, c.faces > 1) << c.faces;
    for (int i = 0; i < obs.tagCount; ++i) {
      EXPECT_GE(obs.tagIds[static_cast<std::size_t>(i)], 10);
      EXPECT_LE(obs.tagIds[static_cast<std::size_t>(i)], 15);
      if (i > 0) {
        EXPECT_LT(obs.tagIds[static_cast<std::size_t>(i - 1)],
                  obs.tagIds[static_cast<std::size_t>(i)]);
      }
    }
    EXPECT_LT((obs.pose.positionM - truth.positionM).norm(), 0.0005) << c.faces;
    EXPECT_LT(angleErrorDeg(obs.pose, truth), 0.2) << c.faces;
  }
}

// Turning through 360 degrees about two axes in 3-degree steps: no frame lost, accuracy kept.
TEST_F(TagBundleTest, TurningCubeIsTrackedThroughAFullTurnWithoutLosingAFrame) {
  make(cube_);
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, 0.2).normalized();
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()));
  double pos2 = 0, ang2 = 0, posMax = 0, angMax = 0;
  int tracked = 0;
  constexpr int kSteps = 120;
  for (int s = 0; s <= kSteps; ++s) {
    const Pose truth =
        cubePose(0.5, Eigen::AngleAxisd(2 * std::numbers::pi * s / kSteps, axis) * tilt);
    const TargetObservation obs = run(cube_, truth);
    ASSERT_TRUE(obs.found) << "step " << s;
    tracked += (obs.flags & obsflags::kTracked) != 0;
    const double p = (obs.pose.positionM - truth.positionM).norm();
    const double a = angleErrorDeg(obs.pose, truth);
    pos2 += p * p;
    ang2 += a * a;
    posMax = std::max(posMax, p);
    if (p > 0.0004 || a > 0.15) {
      std::printf("step %d: %.3f mm %.3f deg, %d tags (%d %d %d), reprojection %.3f px, flags %x\n",
                  s, p * 1000, a, obs.tagCount, obs.tagIds[0], obs.tagIds[1], obs.tagIds[2],
                  obs.reprojectionErrorPx, obs.flags);
    }
    angMax = std::max(angMax, a);
  }
  std::printf(
      "cube 360: position RMS %.4f mm (max %.4f), angle RMS %.4f deg (max %.4f), "
      "%d of %d frames tracked\n",
      1000 * std::sqrt(pos2 / (kSteps + 1)), 1000 * posMax, std::sqrt(ang2 / (kSteps + 1)), angMax,
      tracked, kSteps + 1);
  EXPECT_LT(posMax, 0.0005);
  EXPECT_LT(angMax, 0.2);
  EXPECT_GT(tracked, kSteps / 2);
}

// A plate of four tags where the layout misplaces one by 4 mm: that tag is rejected as an
// outlier and the others give the plate's pose.
TEST_F(TagBundleTest, MisplacedTagIsRejectedAsAnOutlier) {
  TagLayout plate;
  plate.name = "plate";
  plate.family = TagFamily::kTag36h11;
  for (int i = 0; i < 4; ++i) {
    BundleTag t;
    t.tagId = 20 + i;
    t.sizeM = 0.04;
    t.paperM = 0.05;
    t.tagToObject.positionM = Eigen::Vector3d((i % 2) * 0.06 - 0.03, (i / 2) * 0.06 - 0.03, 0);
    plate.tags.push_back(t);
  }
  TagLayout wrong = plate;
  wrong.tags[2].tagToObject.positionM.x() += 0.004;
  AprilTagOptions o;
  o.trackingMode = false;
  make(wrong, o);
  Pose truth;
  truth.positionM = Eigen::Vector3d(0.02, 0.01, 0.6);
  truth.orientation = orientationFromRollPitchYaw({0.3, 0.35, -0.25});
  const TargetObservation obs = run(plate, truth);
  std::printf("plate: found %d, %d tags, reprojection %.3f px, flags %x\n", obs.found, obs.tagCount,
              obs.reprojectionErrorPx, obs.flags);
  ASSERT_TRUE(obs.found);
  EXPECT_EQ(obs.tagCount, 3);
  for (int i = 0; i < obs.tagCount; ++i) EXPECT_NE(obs.tagIds[static_cast<std::size_t>(i)], 22);
  EXPECT_LT((obs.pose.positionM - truth.positionM).norm(), 0.001);
  EXPECT_LT(angleErrorDeg(obs.pose, truth), 0.3);
}

}  // namespace
}  // namespace edgetrack
