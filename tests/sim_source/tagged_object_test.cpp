// SPDX-License-Identifier: Apache-2.0
// Tests of tagged objects as renderer targets: validation, placement, a cube's self-occlusion.
#include "sim_source/tagged_object.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <set>
#include <vector>

#include "tests/sim_source/tag_detect.h"

namespace edgetrack {
namespace {

constexpr double kEdge = 0.05;
constexpr double kTag = 0.04;

TagLayout cube() { return cubeLayout("cube", TagFamily::kTag36h11, kEdge, kTag, 10); }

Pose poseAt(double x, double y, double z, const RollPitchYaw& angles = {}) {
  Pose pose;
  pose.positionM = Eigen::Vector3d(x, y, z);
  pose.orientation = orientationFromRollPitchYaw(angles);
  return pose;
}

TEST(TaggedObjectProblemTest, AcceptsTheReadyMadeCubeAndFreeTags) {
  EXPECT_EQ(taggedObjectProblem(cube()), "");
  TagLayout plate;
  plate.name = "plate";
  plate.tags.push_back({1, 0.03, 0.04, Pose{}});
  plate.tags.push_back({2, 0.03, 0.04, poseAt(0.05, 0, 0)});
  EXPECT_EQ(taggedObjectProblem(plate), "");
  EXPECT_EQ(taggedObjectTargetCount(plate), 2u);
  EXPECT_EQ(taggedObjectTargetCount(cube()), 6u);
}

TEST(TaggedObjectProblemTest, RefusesTagsThatDoNotSitOnTheCubesFaces) {
  TagLayout layout = cube();
  layout.tags[2].tagToObject.positionM *= 1.1;  // floating off its face
  EXPECT_NE(taggedObjectProblem(layout).find("not centred on a face"), std::string::npos);
  layout = cube();
  layout.tags[1].tagToObject = layout.tags[0].tagToObject;  // two tags on one face
  EXPECT_NE(taggedObjectProblem(layout).find("same cube face"), std::string::npos);
  layout = cubeLayout("big", TagFamily::kTag36h11, kEdge, 0.06, 0);
  EXPECT_NE(taggedObjectProblem(layout), "");  // larger than its face (validateLayout's paper)
  // tagStandard41h12's ink is 9/5 of its size: 40 mm tags need 72 mm faces.
  layout = cubeLayout("41", TagFamily::kTagStandard41h12, kEdge, kTag, 0);
  EXPECT_NE(taggedObjectProblem(layout).find("does not fit"), std::string::npos);
  TagLayout plate;
  plate.tags.push_back({1, 0.03, 0.03, Pose{}});
  plate.family = TagFamily::kTagStandard41h12;
  EXPECT_NE(taggedObjectProblem(plate).find("paperM"), std::string::npos);
  plate.tags[0].tagId = 99999;
  EXPECT_NE(taggedObjectProblem(plate).find("id"), std::string::npos);
}

TEST(AppendTaggedObjectTest, AddsSixFacesOfOneSolidOrNothingWhenFull) {
  Scene scene;
  const Pose pose = poseAt(0, 0, 0.5);
  ASSERT_EQ(appendTaggedObject(scene, 7, cube(), pose), 0);
  ASSERT_EQ(scene.count, 6u);
  for (uint32_t i = 0; i < 6; ++i) {
    EXPECT_EQ(scene.targets[i].id, 7);
    EXPECT_EQ(scene.targets[i].solid, 8u);
    EXPECT_EQ(scene.targets[i].kind, PatternKind::kAprilTag);
    EXPECT_DOUBLE_EQ(scene.targets[i].tag.paperM, kEdge);
    EXPECT_EQ(scene.targets[i].tag.tagId, 10 + static_cast<int>(i));
    // Each face's tag frame is the object pose times the layout's tagToObject.
    const Eigen::Vector3d expected =
        pose.orientation * cube().tags[i].tagToObject.positionM + pose.positionM;
    EXPECT_LT((scene.targets[i].pose.positionM - expected).norm(), 1e-12);
  }
  scene.count = kMaxSceneTargets - 5;
  EXPECT_EQ(appendTaggedObject(scene, 8, cube(), pose), -ENOSPC);
  EXPECT_EQ(scene.count, kMaxSceneTargets - 5);
}

TEST(AppendTaggedObjectTest, AFaceWithoutATagIsBlankPaper) {
  TagLayout layout = cube();
  layout.tags.erase(layout.tags.begin() + 4);  // no tag on +z
  Scene scene;
  ASSERT_EQ(appendTaggedObject(scene, 1, layout, poseAt(0, 0, 0.5)), 0);
  ASSERT_EQ(scene.count, 6u);
  EXPECT_EQ(scene.targets[4].tag.tagId, -1);
  EXPECT_LT((scene.targets[4].pose.positionM - Eigen::Vector3d(0, 0, 0.5 + kEdge / 2)).norm(),
            1e-12);
}

class TaggedCubeRenderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    dut_ = Renderer::create(camera_, &error);
    ASSERT_NE(dut_, nullptr) << "EGL/GLES renderer unavailable: " << error;
  }
  std::vector<uint8_t> render(const Scene& scene) {
    std::vector<uint8_t> out(static_cast<std::size_t>(camera_.width) * camera_.height);
    EXPECT_EQ(dut_->render(scene, PixelFormat::kGray8, out.data(), camera_.width), 0)
        << dut_->lastError();
    return out;
  }
  CameraModel camera_ = CameraModel::fromVerticalFov(1920, 1080, 60.0);
  std::unique_ptr<Renderer> dut_;
};

TEST_F(TaggedCubeRenderTest, OnlyTheFacesTurnedToTheCameraAreDetected) {
  // Turned so that three faces face the camera, all steeply enough to be read.
  const Pose pose = poseAt(0.0, 0.0, 0.35, {.rollRad = 0.3, .pitchRad = 0.6, .yawRad = 0.7});
  Scene scene;
  const TagLayout layout = cube();
  ASSERT_EQ(appendTaggedObject(scene, 1, layout, pose), 0);
  const std::vector<uint8_t> image = render(scene);
  std::set<int> facing;
  for (uint32_t i = 0; i < 6; ++i) {
    const SceneTarget& t = scene.targets[i];
    const Eigen::Vector3d into = t.pose.orientation * Eigen::Vector3d::UnitZ();
    if (into.dot(t.pose.positionM.normalized()) > 0.3) facing.insert(t.tag.tagId);
  }
  ASSERT_EQ(facing.size(), 3u) << "the pose must show three faces";
  const auto found = testing::detectTags(image.data(), camera_.width, camera_.height, camera_.width,
                                         TagFamily::kTag36h11);
  std::set<int> ids;
  for (const testing::Detection& d : found) {
    ids.insert(d.id);
    const SceneTarget& t = scene.targets[static_cast<std::size_t>(d.id - 10)];
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d p =
          t.pose.orientation * testing::tagCornerOfDetectionIndex(k, kTag) + t.pose.positionM;
      const Eigen::Vector2d truth(camera_.fx * p.x() / p.z() + camera_.cx,
                                  camera_.fy * p.y() / p.z() + camera_.cy);
      EXPECT_LE((d.corners[k] - truth).norm(), 0.3) << "tag " << d.id << " corner " << k;
    }
  }
  EXPECT_EQ(ids, facing);
}

TEST_F(TaggedCubeRenderTest, BackFacesAreHiddenSoTheSilhouetteMeetsTheBackground) {
  // The whole cube and the cube without the faces turned away must be the same image: a back
  // face drawn as a sheet would show grey along the silhouette.
  const Pose pose = poseAt(0.01, -0.01, 0.3, {.rollRad = 0.2, .pitchRad = 0.5, .yawRad = -0.6});
  Scene whole;
  ASSERT_EQ(appendTaggedObject(whole, 1, cube(), pose), 0);
  Scene front;
  Scene asSheets;
  for (uint32_t i = 0; i < whole.count; ++i) {
    const SceneTarget& t = whole.targets[i];
    const bool facing = (t.pose.orientation * Eigen::Vector3d::UnitZ()).dot(t.pose.positionM) > 0;
    if (facing) front.targets[front.count++] = t;
    asSheets.targets[asSheets.count] = t;
    asSheets.targets[asSheets.count++].solid = 0;
  }
  ASSERT_LT(front.count, 6u);
  whole.background = front.background = asSheets.background = Background::flat(0, 0, 0);
  const std::vector<uint8_t> a = render(whole);
  const std::vector<uint8_t> b = render(front);
  EXPECT_EQ(a, b);
  // And the same faces as free-standing sheets differ: their backs show (the test can fail).
  EXPECT_NE(a, render(asSheets));
}

TEST_F(TaggedCubeRenderTest, EdgesBetweenVisibleFacesShowNoBackground) {
  // Blank faces on a black background: along the edge two visible faces share, every pixel lies
  // between the two faces' brightness; a seam would let the black through.
  TagLayout blank = cube();
  blank.tags.clear();
  blank.tags.push_back(cube().tags[0]);                    // one tag so the layout is valid
  blank.tags[0].tagToObject = cube().tags[5].tagToObject;  // on the -z face, away from view
  const Pose pose = poseAt(0, 0, 0.3, {.yawRad = 0.6});    // +x... faces: -z and one side
  Scene scene;
  ASSERT_EQ(appendTaggedObject(scene, 1, blank, pose), 0);
  scene.background = Background::flat(0, 0, 0);
  const std::vector<uint8_t> image = render(scene);
  // The edge shared by the -z face (seen head-on-ish) and the side face turned to the camera:
  // the cube's corner points (+-e/2, y, -e/2) in the object frame.
  const double h = kEdge / 2;
  int checked = 0;
  int seams = 0;
  for (double x : {-h, h}) {
    const Eigen::Vector3d a = pose.orientation * Eigen::Vector3d(x, -0.6 * h, -h) + pose.positionM;
    const Eigen::Vector3d b = pose.orientation * Eigen::Vector3d(x, 0.6 * h, -h) + pose.positionM;
    // Visible edge only if the side face x is turned to the camera.
    const Eigen::Vector3d sideInto = pose.orientation * Eigen::Vector3d(-x / h, 0, 0);
    const Eigen::Vector3d sideCentre = pose.orientation * Eigen::Vector3d(x, 0, 0) + pose.positionM;
    if (sideInto.dot(sideCentre) <= 0) continue;
    for (int k = 0; k <= 20; ++k) {
      const Eigen::Vector3d p = a + (b - a) * (k / 20.0);
      const double u = camera_.fx * p.x() / p.z() + camera_.cx;
      const double v = camera_.fy * p.y() / p.z() + camera_.cy;
      const int iu = static_cast<int>(std::lround(u));
      const int iv = static_cast<int>(std::lround(v));
      const int left = image[static_cast<std::size_t>(iv) * camera_.width + iu - 4];
      const int right = image[static_cast<std::size_t>(iv) * camera_.width + iu + 4];
      const int at = image[static_cast<std::size_t>(iv) * camera_.width + iu];
      ++checked;
      if (at < std::min(left, right) - 1) ++seams;
    }
  }
  EXPECT_GT(checked, 10);
  EXPECT_EQ(seams, 0);
}

}  // namespace
}  // namespace edgetrack
