// SPDX-License-Identifier: Apache-2.0
// Tests of the ray-casting renderer: geometry conventions, sub-pixel edge accuracy, compositing.
#include "sim_source/renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <vector>

#include <Eigen/Eigenvalues>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "sim_source/tag_pattern.h"
#include "sim_source/tagged_object.h"
#include "tests/sim_source/tag_detect.h"

namespace edgetrack {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

CameraModel defaultCamera() { return CameraModel::fromVerticalFov(1920, 1080, 60.0); }

// The test's own pinhole projection, independent of the renderer's shader maths.
Eigen::Vector2d project(const CameraModel& c, const Pose& pose, const Eigen::Vector3d& pTarget) {
  const Eigen::Vector3d p = pose.orientation * pTarget + pose.positionM;
  return {c.fx * p.x() / p.z() + c.cx, c.fy * p.y() / p.z() + c.cy};
}

Pose poseAt(double x, double y, double z, const RollPitchYaw& angles = {}) {
  Pose pose;
  pose.positionM = Eigen::Vector3d(x, y, z);
  pose.orientation = orientationFromRollPitchYaw(angles);
  return pose;
}

struct Image {
  int width = 0;
  int height = 0;
  int stride = 0;
  std::vector<uint8_t> pixels;
  double at(int u, int v) const { return pixels[static_cast<std::size_t>(v) * stride + u]; }
  double atNearest(const Eigen::Vector2d& uv) const {
    return at(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())));
  }
};

class RendererTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    dut_ = Renderer::create(camera_, &error);
    ASSERT_NE(dut_, nullptr) << "EGL/GLES renderer unavailable: " << error;
  }

  Image render(const Scene& scene, PixelFormat format = PixelFormat::kGray8, int padBytes = 0) {
    Image image;
    image.width = camera_.width;
    image.height = camera_.height;
    image.stride = camera_.width * bytesPerPixel(format) + padBytes;
    image.pixels.assign(static_cast<std::size_t>(image.stride) * image.height, 0xAB);
    const int rc = dut_->render(scene, format, image.pixels.data(), image.stride);
    EXPECT_EQ(rc, 0) << dut_->lastError();
    return image;
  }

  static Scene oneBoard(const Pose& pose, double squareSizeM = 0.005) {
    Scene scene;
    scene.count = 1;
    scene.targets[0].id = 7;
    scene.targets[0].board.squareSizeM = squareSizeM;
    scene.targets[0].pose = pose;
    return scene;
  }

  // Where a dark/bright step crosses image row v (or column u if `alongColumn`), from the
  // coverage sum over a window [c0, c1] holding the whole transition: with c_n the pixel value
  // normalised between the plateau before (0) and after (1) the window,
  // edge = c1 + 0.5 - sum(c_n).
  static double measureEdge(const Image& image, int line, double approx, bool alongColumn) {
    const auto value = [&](int i) { return alongColumn ? image.at(line, i) : image.at(i, line); };
    const int c0 = static_cast<int>(std::floor(approx)) - 3;
    const int c1 = static_cast<int>(std::floor(approx)) + 4;
    const double before = (value(c0 - 3) + value(c0 - 2) + value(c0 - 1)) / 3.0;
    const double after = (value(c1 + 1) + value(c1 + 2) + value(c1 + 3)) / 3.0;
    double sum = 0;
    for (int i = c0; i <= c1; ++i) sum += (value(i) - before) / (after - before);
    return c1 + 0.5 - sum;
  }

  // Largest error over many rows between the measured and the projected crossing of the board
  // line x = 0 (a square boundary), inside square band j = 0 (board y in [-s, 0]).
  double worstVerticalEdgeError(const Pose& pose, double squareSizeM) {
    const Image image = render(oneBoard(pose, squareSizeM));
    const double s = squareSizeM;
    const Eigen::Vector2d a = project(camera_, pose, {0, -0.8 * s, 0});
    const Eigen::Vector2d b = project(camera_, pose, {0, -0.2 * s, 0});
    double worst = 0;
    int rows = 0;
    for (int v = static_cast<int>(std::ceil(std::min(a.y(), b.y())));
         v <= static_cast<int>(std::floor(std::max(a.y(), b.y()))); ++v) {
      // The projected line through a and b is exact: homographies keep lines straight.
      const double truth = a.x() + (b.x() - a.x()) * (v - a.y()) / (b.y() - a.y());
      worst = std::max(worst, std::abs(measureEdge(image, v, truth, false) - truth));
      ++rows;
    }
    EXPECT_GE(rows, 10);
    return worst;
  }

  void report(double worstErrorPx) {
    RecordProperty("worst_error_px", std::to_string(worstErrorPx));
    std::printf("worst edge error: %.4f px\n", worstErrorPx);
  }

  CameraModel camera_ = defaultCamera();
  std::unique_ptr<Renderer> dut_;
};

TEST(RendererCreateTest, RejectsZeroSizeCamera) {
  CameraModel camera = defaultCamera();
  camera.width = 0;
  std::string error;
  EXPECT_EQ(Renderer::create(camera, &error), nullptr);
  EXPECT_NE(error.find("image_width"), std::string::npos) << error;
}

TEST(RendererCreateTest, RejectsDistortionThatFoldsTheImageBack) {
  CameraModel camera = defaultCamera();
  camera.distortion[0] = -0.6;  // r (1 - 0.6 r^2) peaks at r = 0.75, inside the 1080p image
  std::string error;
  EXPECT_EQ(Renderer::create(camera, &error), nullptr);
  EXPECT_NE(error.find("distortion"), std::string::npos) << error;
}

TEST(RendererCreateTest, AcceptsAUsbCameraLikeDistortion) {
  CameraModel camera = defaultCamera();
  camera.distortion = {-0.12, 0.02, 0.0005, -0.0003, 0.0};
  std::string error;
  EXPECT_NE(Renderer::create(camera, &error), nullptr) << error;
}

// The test's own OpenCV distortion model (k1 k2 p1 p2 k3), independent of the shader's.
Eigen::Vector2d projectDistorted(const CameraModel& c, const Pose& pose, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = pose.orientation * p + pose.positionM;
  const double x = q.x() / q.z();
  const double y = q.y() / q.z();
  const auto& d = c.distortion;
  const double r2 = x * x + y * y;
  const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
  return {c.fx * xd + c.cx, c.fy * yd + c.cy};
}

class DistortedRendererTest : public RendererTest {
 protected:
  void SetUp() override {
    camera_.distortion = {-0.12, 0.02, 0.0005, -0.0003, 0.0};
    RendererTest::SetUp();
  }
};

TEST_F(DistortedRendererTest, EdgeLandsWhereTheDistortionModelPutsIt) {
  // A vertical square boundary far off-centre, where barrel distortion moves it by many pixels
  // and bends it: each row's crossing must match the model per pixel.
  const double z = 0.3;
  const double s = 0.02;
  const Pose pose = poseAt(0.22, 0.08, z, {0.1, 0.2, -0.3});
  const Image image = render(oneBoard(pose, s));
  std::vector<Eigen::Vector2d> curve;
  for (int k = 0; k <= 4000; ++k) {
    curve.push_back(projectDistorted(camera_, pose, {0, -s * (0.8 - 0.6 * k / 4000.0), 0}));
  }
  const double shift = (curve[2000] - project(camera_, pose, {0, -0.5 * s, 0})).norm();
  ASSERT_GT(shift, 20.0) << "the test must sit where distortion matters";
  double worst = 0;
  int rows = 0;
  for (std::size_t k = 1; k < curve.size(); ++k) {
    const Eigen::Vector2d& a = curve[k - 1];
    const Eigen::Vector2d& b = curve[k];
    for (int v = static_cast<int>(std::ceil(std::min(a.y(), b.y())));
         v <= std::floor(std::max(a.y(), b.y())) && a.y() != b.y(); ++v) {
      if (v == std::ceil(std::max(a.y(), b.y()))) continue;
      const double truth = a.x() + (b.x() - a.x()) * (v - a.y()) / (b.y() - a.y());
      worst = std::max(worst, std::abs(measureEdge(image, v, truth, false) - truth));
      ++rows;
    }
  }
  EXPECT_GE(rows, 10);
  report(worst);
  EXPECT_LE(worst, 0.03);
}

TEST_F(DistortedRendererTest, ClutteredBackgroundIsBusyAndFixedBySeed) {
  Scene scene;
  scene.background = Background::clutter(5);
  const Image a = render(scene);
  const Image b = render(scene);
  scene.background = Background::clutter(6);
  const Image c = render(scene);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_NE(a.pixels, c.pixels);
  double sum = 0, sum2 = 0;
  for (uint8_t p : a.pixels) {
    sum += p;
    sum2 += double(p) * p;
  }
  const double n = double(a.pixels.size());
  EXPECT_GT(std::sqrt(sum2 / n - (sum / n) * (sum / n)), 20.0) << "clutter should not be flat";
}

TEST_F(RendererTest, ReportsLlvmpipeOrAnotherRenderer) {
  EXPECT_STRNE(dut_->glRendererName(), "");
  EXPECT_EQ(dut_->camera().width, 1920);
}

TEST_F(RendererTest, RejectsBadArguments) {
  std::vector<uint8_t> out(static_cast<std::size_t>(camera_.width) * camera_.height * 3);
  Scene scene;
  EXPECT_EQ(dut_->render(scene, PixelFormat::kGray8, nullptr, camera_.width), -EINVAL);
  EXPECT_EQ(dut_->render(scene, PixelFormat::kGray8, out.data(), camera_.width - 1), -EINVAL);
  EXPECT_NE(std::string(dut_->lastError()).find("stride"), std::string::npos);
  EXPECT_EQ(dut_->render(scene, PixelFormat::kYuyv, out.data(), camera_.width * 2), -EINVAL);
  scene.count = kMaxSceneTargets + 1;
  EXPECT_EQ(dut_->render(scene, PixelFormat::kGray8, out.data(), camera_.width), -EINVAL);
  scene = oneBoard(poseAt(0, 0, 0.3));
  scene.targets[0].board.squaresX = 1;
  EXPECT_EQ(dut_->render(scene, PixelFormat::kGray8, out.data(), camera_.width), -EINVAL);
  EXPECT_NE(std::string(dut_->lastError()).find("squaresX"), std::string::npos);
  scene = oneBoard(poseAt(0, 0, 0.3));
  scene.settings.supersamples = 0;
  EXPECT_EQ(dut_->render(scene, PixelFormat::kGray8, out.data(), camera_.width), -EINVAL);
  // A good call afterwards still works and clears the error.
  EXPECT_EQ(
      dut_->render(oneBoard(poseAt(0, 0, 0.3)), PixelFormat::kGray8, out.data(), camera_.width), 0);
  EXPECT_STREQ(dut_->lastError(), "");
}

TEST_F(RendererTest, FlatBackgroundFillsAnEmptyScene) {
  Scene scene;
  scene.background = Background::flat(0.2f, 0.2f, 0.2f);
  const Image image = render(scene);
  const auto [lo, hi] = std::minmax_element(image.pixels.begin(), image.pixels.end());
  EXPECT_EQ(*lo, 51);
  EXPECT_EQ(*hi, 51);
}

TEST_F(RendererTest, SkyGradientRunsFromTopToBottomColour) {
  Scene scene;
  scene.background = Background::sky();
  const Image image = render(scene, PixelFormat::kRgb8);
  const auto channel = [&](int u, int v, int c) {
    return image.pixels[static_cast<std::size_t>(v) * image.stride + u * 3 + c];
  };
  for (int c = 0; c < 3; ++c) {
    // Within one grey level: x.5 products round either way in single precision.
    EXPECT_NEAR(channel(0, 0, c), scene.background.top[c] * 255.0, 1.0);
    EXPECT_NEAR(channel(1919, 1079, c), scene.background.bottom[c] * 255.0, 1.0);
    EXPECT_EQ(channel(0, 500, c), channel(1919, 500, c));  // constant along rows
  }
  for (int v = 1; v < 1080; ++v) EXPECT_GE(channel(100, v, 0), channel(100, v - 1, 0));
}

TEST_F(RendererTest, SquareZeroZeroIsDarkAndSquareOneZeroBright) {
  const Pose pose = poseAt(-0.02, -0.0125, 0.3);
  const Image image = render(oneBoard(pose));
  const double s = 0.005;
  const double dark = image.atNearest(project(camera_, pose, {-0.5 * s, -0.5 * s, 0}));
  const double bright = image.atNearest(project(camera_, pose, {0.5 * s, -0.5 * s, 0}));
  EXPECT_LT(dark, 40);
  EXPECT_GT(bright, 200);
}

TEST_F(RendererTest, PatternChangesAtTheProjectedInnerCorner) {
  const Pose pose = poseAt(-0.02, -0.0125, 0.3);
  const Image image = render(oneBoard(pose));
  const Eigen::Vector2d corner = project(camera_, pose, Eigen::Vector3d::Zero());
  // Three pixels into each quadrant around the corner: squares (0,0) and (1,1) dark, (1,0) and
  // (0,1) bright.
  const double upLeft = image.atNearest(corner + Eigen::Vector2d(-3, -3));
  const double downRight = image.atNearest(corner + Eigen::Vector2d(3, 3));
  const double upRight = image.atNearest(corner + Eigen::Vector2d(3, -3));
  const double downLeft = image.atNearest(corner + Eigen::Vector2d(-3, 3));
  EXPECT_LT(upLeft, 40);
  EXPECT_LT(downRight, 40);
  EXPECT_GT(upRight, 200);
  EXPECT_GT(downLeft, 200);
  // At the corner itself the four quadrants average to mid grey.
  EXPECT_NEAR(image.atNearest(corner), 0.5 * (upLeft + upRight), 40);
}

TEST_F(RendererTest, RollOf180DegreesMovesSquareZeroZeroToTheOtherSide) {
  // The checker alone is symmetric about the origin corner; the board's extent is not: squares
  // reach 9 squares along +x but only 1 along -x.
  const double s = 0.005;
  const Pose upright = poseAt(0, 0, 0.3);
  const Pose rolled = poseAt(0, 0, 0.3, {.rollRad = 180 * kDeg});
  const Image a = render(oneBoard(upright));
  const Image b = render(oneBoard(rolled));
  const Eigen::Vector2d farSide = project(camera_, upright, {8.5 * s, -0.5 * s, 0});
  const Eigen::Vector2d nearSide = project(camera_, upright, {-3.0 * s, -0.5 * s, 0});
  const double background = a.at(0, 0);
  EXPECT_GT(a.atNearest(farSide), 200);         // square (9, 0): 9 + 0 is odd, so white
  EXPECT_EQ(b.atNearest(farSide), background);  // the board now extends the other way
  EXPECT_EQ(a.atNearest(nearSide), background);
  EXPECT_NE(b.atNearest(nearSide), background);
  // Square (0,0) under the roll lands where the projection says, and is still dark.
  const Eigen::Vector2d square00 = project(camera_, rolled, {-0.5 * s, -0.5 * s, 0});
  EXPECT_GT(square00.x(), project(camera_, rolled, Eigen::Vector3d::Zero()).x());
  EXPECT_LT(b.atNearest(square00), 40);
}

TEST_F(RendererTest, VerticalEdgeLandsAtItsSubPixelPosition) {
  // Fronto-parallel: the boundary x = 0 between squares 0 and 1 projects to u = 960.37.
  const double z = 0.3;
  const double s = 0.02;
  const double x = (960.37 - camera_.cx) * z / camera_.fx;
  const Pose pose = poseAt(x, 0.5 * s, z);
  ASSERT_NEAR(project(camera_, pose, Eigen::Vector3d::Zero()).x(), 960.37, 1e-9);
  const double worst = worstVerticalEdgeError(pose, s);
  report(worst);
  EXPECT_LE(worst, 0.02);
}

TEST_F(RendererTest, HorizontalEdgeLandsAtItsSubPixelPosition) {
  const double z = 0.3;
  const double s = 0.02;
  const double y = (540.21 - camera_.cy) * z / camera_.fy;
  const Pose pose = poseAt(-0.5 * s, y, z);  // column band i = 1 (x in [0, s]) around cx
  const Image image = render(oneBoard(pose, s));
  const Eigen::Vector2d left = project(camera_, pose, {0.2 * s, 0, 0});
  const Eigen::Vector2d right = project(camera_, pose, {0.8 * s, 0, 0});
  ASSERT_NEAR(left.y(), 540.21, 1e-9);
  double worst = 0;
  for (int u = static_cast<int>(std::ceil(left.x())); u <= static_cast<int>(right.x()); ++u) {
    worst = std::max(worst, std::abs(measureEdge(image, u, 540.21, true) - 540.21));
  }
  report(worst);
  EXPECT_LE(worst, 0.02);
}

TEST_F(RendererTest, SlantedEdgeOfARolledBoardFollowsTheProjection) {
  const double worst =
      worstVerticalEdgeError(poseAt(0.0011, 0.0102, 0.3, {.rollRad = 20 * kDeg}), 0.02);
  report(worst);
  EXPECT_LE(worst, 0.02);
}

TEST_F(RendererTest, EdgeOfAPitchedBoardFollowsTheProjection) {
  const double worst =
      worstVerticalEdgeError(poseAt(0.0013, 0.0104, 0.3, {.pitchRad = 30 * kDeg}), 0.02);
  report(worst);
  EXPECT_LE(worst, 0.02);
}

TEST_F(RendererTest, EdgeOfARolledPitchedYawedBoardFollowsTheProjection) {
  const RollPitchYaw angles{.rollRad = 15 * kDeg, .pitchRad = 25 * kDeg, .yawRad = -20 * kDeg};
  const double worst = worstVerticalEdgeError(poseAt(0.0017, 0.0093, 0.3, angles), 0.02);
  report(worst);
  EXPECT_LE(worst, 0.02);
}

TEST_F(RendererTest, NearerBoardOccludesFartherOneInEitherOrder) {
  Scene both;
  both.count = 2;
  both.targets[0].id = 1;
  both.targets[0].pose = poseAt(-0.02, -0.0125, 0.3);
  both.targets[1].id = 2;
  both.targets[1].board.squareSizeM = 0.01;
  both.targets[1].pose = poseAt(-0.03, -0.02, 0.45, {.rollRad = 10 * kDeg});
  Scene swapped = both;
  std::swap(swapped.targets[0], swapped.targets[1]);
  Scene nearOnly = both;
  nearOnly.count = 1;
  Scene farOnly = swapped;
  farOnly.count = 1;

  const Image a = render(both);
  const Image b = render(swapped);
  EXPECT_EQ(a.pixels, b.pixels);
  const Image nearImage = render(nearOnly);
  const Image farImage = render(farOnly);
  const Image empty = render(Scene{});
  int nearPixels = 0;
  int farPixels = 0;
  for (int v = 0; v < a.height; ++v) {
    for (int u = 0; u < a.width; ++u) {
      const bool nearSeen = nearImage.at(u, v) != empty.at(u, v);
      // Away from the near board's anti-aliased outline, each pixel shows exactly one board.
      bool interior = true;
      for (int dv = -1; dv <= 1 && interior; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const int uu = std::clamp(u + du, 0, a.width - 1);
          const int vv = std::clamp(v + dv, 0, a.height - 1);
          if ((nearImage.at(uu, vv) != empty.at(uu, vv)) != nearSeen) interior = false;
        }
      }
      if (!interior) continue;
      if (nearSeen) {
        ASSERT_EQ(a.at(u, v), nearImage.at(u, v)) << u << "," << v;
        ++nearPixels;
      } else {
        ASSERT_EQ(a.at(u, v), farImage.at(u, v)) << u << "," << v;
        if (farImage.at(u, v) != empty.at(u, v)) ++farPixels;
      }
    }
  }
  EXPECT_GT(nearPixels, 10000);
  EXPECT_GT(farPixels, 10000);
}

TEST_F(RendererTest, BackOfABoardIsUniformDullGrey) {
  const Pose pose = poseAt(0.02, -0.0125, 0.3, {.yawRad = 180 * kDeg});
  Scene scene = oneBoard(pose);
  const Image image = render(scene);
  const double s = 0.005;
  // The back: every square centre shows the same grey, backAlbedo * (ambient + diffuse * 1).
  const double expected = std::round(255.0 * scene.material.backAlbedo);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(image.atNearest(project(camera_, pose, {(i - 0.5) * s, 2.5 * s, 0})), expected);
  }
}

TEST_F(RendererTest, GrayIsTheLumaOfRgb) {
  Scene scene = oneBoard(poseAt(-0.02, -0.0125, 0.3, {.rollRad = 0.3, .pitchRad = 0.2}));
  scene.background = Background::sky();
  const Image gray = render(scene, PixelFormat::kGray8);
  const Image rgb = render(scene, PixelFormat::kRgb8);
  int worst = 0;
  for (int v = 0; v < gray.height; v += 3) {
    for (int u = 0; u < gray.width; u += 3) {
      const uint8_t* p = &rgb.pixels[static_cast<std::size_t>(v) * rgb.stride + u * 3];
      const double luma = 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
      worst = std::max(worst, static_cast<int>(std::ceil(std::abs(gray.at(u, v) - luma))));
    }
  }
  EXPECT_LE(worst, 1);
}

TEST_F(RendererTest, StrideLeavesPaddingUntouched) {
  const Scene scene = oneBoard(poseAt(-0.02, -0.0125, 0.3));
  for (PixelFormat format : {PixelFormat::kGray8, PixelFormat::kRgb8}) {
    const int bpp = bytesPerPixel(format);
    const Image tight = render(scene, format);
    const Image padded = render(scene, format, 7);  // 7: not a multiple of 3 bytes either
    for (int v = 0; v < tight.height; ++v) {
      const uint8_t* t = &tight.pixels[static_cast<std::size_t>(v) * tight.stride];
      const uint8_t* p = &padded.pixels[static_cast<std::size_t>(v) * padded.stride];
      ASSERT_TRUE(std::equal(t, t + tight.width * bpp, p)) << "row " << v;
      for (int i = tight.width * bpp; i < padded.stride; ++i) ASSERT_EQ(p[i], 0xAB);
    }
  }
}

TEST_F(RendererTest, RendersAFullHdGrayFrameOfTheDefaultScene) {
  Scene scene = oneBoard(poseAt(-0.02, -0.0125, 0.3, {.rollRad = 0.2, .pitchRad = 0.3}));
  std::vector<uint8_t> out(static_cast<std::size_t>(camera_.width) * camera_.height);
  ASSERT_EQ(dut_->render(scene, PixelFormat::kGray8, out.data(), camera_.width), 0);  // warm-up
  const auto start = std::chrono::steady_clock::now();
  constexpr int kFrames = 5;
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_EQ(dut_->render(scene, PixelFormat::kGray8, out.data(), camera_.width), 0);
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() /
      kFrames;
  RecordProperty("render_ms", std::to_string(ms));
  std::printf("1920x1080 GRAY8, default board at 0.3 m: %.1f ms per frame\n", ms);
}

// ---- AprilTags -------------------------------------------------------------------------------

// OpenCV's own projection of tag-frame points, the reference the tests compare corners with.
std::vector<Eigen::Vector2d> cvProject(const CameraModel& c, const Pose& pose,
                                       const std::vector<Eigen::Vector3d>& points) {
  std::vector<cv::Point3d> object;
  for (const Eigen::Vector3d& p : points) object.emplace_back(p.x(), p.y(), p.z());
  double rvec[3];
  double tvec[3];
  pose.toRvecTvec(rvec, tvec);
  const cv::Matx33d k(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const std::vector<double> dist(c.distortion.begin(), c.distortion.end());
  std::vector<cv::Point2d> image;
  cv::projectPoints(object, cv::Vec3d(rvec), cv::Vec3d(tvec), k, dist, image);
  std::vector<Eigen::Vector2d> out;
  for (const cv::Point2d& p : image) out.emplace_back(p.x, p.y);
  return out;
}

Scene oneTag(const Pose& pose, TagFamily family, int tagId, double sizeM, double paperM) {
  Scene scene;
  scene.count = 1;
  scene.targets[0].id = 9;
  scene.targets[0].kind = PatternKind::kAprilTag;
  scene.targets[0].tag = {family, tagId, sizeM, paperM};
  scene.targets[0].pose = pose;
  return scene;
}

// Worst distance between libapriltag's corners p[k] and the projected tag-frame corner that
// renderer.h says p[k] is; +inf if the tag is not found exactly once with that id.
double worstDetectedCornerError(const Image& image, const CameraModel& camera, const Pose& pose,
                                TagFamily family, int tagId, double sizeM) {
  const std::vector<testing::Detection> found =
      testing::detectTags(image.pixels.data(), image.width, image.height, image.stride, family);
  int matches = 0;
  double worst = std::numeric_limits<double>::infinity();
  for (const testing::Detection& d : found) {
    if (d.id != tagId) continue;
    ++matches;
    EXPECT_EQ(d.hamming, 0);
    std::vector<Eigen::Vector3d> corners;
    for (int k = 0; k < 4; ++k) corners.push_back(testing::tagCornerOfDetectionIndex(k, sizeM));
    const std::vector<Eigen::Vector2d> truth = cvProject(camera, pose, corners);
    worst = 0;
    for (int k = 0; k < 4; ++k) worst = std::max(worst, (d.corners[k] - truth[k]).norm());
    if (std::getenv("TAG_DEBUG") != nullptr) {
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d e = d.corners[k] - truth[k];
        std::printf("  p[%d] error (%+.3f, %+.3f)\n", k, e.x(), e.y());
      }
    }
  }
  EXPECT_EQ(found.size(), 1u) << tagFamilyName(family);
  EXPECT_EQ(matches, 1) << tagFamilyName(family) << " id " << tagId;
  return worst;
}

struct TagCase {
  TagFamily family;
  int tagId;
};

constexpr TagCase kTagCases[] = {{TagFamily::kTag36h11, 17},
                                 {TagFamily::kTagStandard41h12, 1234},
                                 {TagFamily::kTag25h9, 30},
                                 {TagFamily::kTag16h5, 11}};

TEST_F(RendererTest, EveryFamilyIsDetectedWithItsIdAndCornersWhereProjected) {
  const double size = 0.05;
  for (const TagCase& c : kTagCases) {
    // Paper with two cells of white beyond the ink on every side.
    const TagFamilyGeometry& g = *tagFamilyGeometry(c.family);
    const double paper = size * (g.inkCells() + 4.0) / g.borderCells;
    const Pose pose = poseAt(0.03, -0.02, 0.4, {.rollRad = 0.3, .pitchRad = 0.35, .yawRad = -0.25});
    const Image image = render(oneTag(pose, c.family, c.tagId, size, paper));
    const double worst = worstDetectedCornerError(image, camera_, pose, c.family, c.tagId, size);
    std::printf("%s id %d at 0.4 m: worst libapriltag corner error %.4f px\n",
                tagFamilyName(c.family), c.tagId, worst);
    RecordProperty(std::string("worst_corner_px_") + tagFamilyName(c.family),
                   std::to_string(worst));
    // The renderer's corners are exact to ~0.005 px (TagBorderEdgesMeetAtTheProjectedCorners);
    // libapriltag's own corners on a tag tilted ~20 degrees are off by up to ~0.16 px, the
    // same for every family at one pose (its edge fit's bias), so this bound is the detector's.
    EXPECT_LE(worst, 0.2) << tagFamilyName(c.family);
  }
}

TEST_F(RendererTest, DetectionCornerIndicesFollowTheTagFrameNotTheImage) {
  // Rolled by 0, 90, 180 and 270 degrees (and a bit more), p[k] stays on the same tag-frame
  // corner: the mapping documented in renderer.h is the tag's, whatever its image orientation.
  for (int quarter = 0; quarter < 4; ++quarter) {
    const Pose pose = poseAt(0, 0, 0.35, {.rollRad = quarter * std::numbers::pi / 2 + 0.2});
    const Image image = render(oneTag(pose, TagFamily::kTag36h11, 5, 0.05, 0.07));
    EXPECT_LE(worstDetectedCornerError(image, camera_, pose, TagFamily::kTag36h11, 5, 0.05), 0.1)
        << "roll " << quarter << " quarter turns";
  }
  // Upright and facing the camera, p[0] is bottom-left and the order is counter-clockwise on
  // screen (rows going down): bottom-left, bottom-right, top-right, top-left.
  const Pose upright = poseAt(0, 0, 0.35);
  const Image image = render(oneTag(upright, TagFamily::kTag36h11, 5, 0.05, 0.07));
  const auto found = testing::detectTags(image.pixels.data(), image.width, image.height,
                                         image.stride, TagFamily::kTag36h11);
  ASSERT_EQ(found.size(), 1u);
  const auto& p = found[0].corners;
  EXPECT_LT(p[0].x(), p[1].x());  // 0 left of 1
  EXPECT_GT(p[0].y(), p[3].y());  // 0 below 3
  EXPECT_GT(p[1].y(), p[2].y());  // 1 below 2
  EXPECT_GT(p[2].x(), p[3].x());  // 2 right of 3
}

// The renderer's own exactness, without a detector: the border square's four outer edges,
// measured row by row (or column by column) by their coverage sums and fitted with lines, meet
// at the projected corners.
TEST_F(RendererTest, TagBorderEdgesMeetAtTheProjectedCorners) {
  const double size = 0.06;
  const Pose pose = poseAt(0.01, 0.015, 0.3, {.rollRad = 0.15, .pitchRad = 0.3, .yawRad = 0.2});
  const Image image = render(oneTag(pose, TagFamily::kTag36h11, 0, size, 0.09));
  const double h = size / 2;
  // Sides as (start, end) in the tag frame, each walked over its middle 60 %.
  const std::array<std::array<Eigen::Vector3d, 2>, 4> sides{{
      {Eigen::Vector3d(-h, -h, 0), Eigen::Vector3d(-h, h, 0)},  // left
      {Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(h, h, 0)},    // right
      {Eigen::Vector3d(-h, -h, 0), Eigen::Vector3d(h, -h, 0)},  // top
      {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0)},    // bottom
  }};
  std::array<Eigen::Vector3d, 4> lines;  // homogeneous image lines a u + b v + c = 0
  double worstEdge = 0;
  for (int s = 0; s < 4; ++s) {
    const Eigen::Vector2d b = project(camera_, pose, sides[s][0] * 0.2 + sides[s][1] * 0.8);
    const Eigen::Vector2d a0 = project(camera_, pose, sides[s][0] * 0.8 + sides[s][1] * 0.2);
    const bool steep = std::abs(b.y() - a0.y()) > std::abs(b.x() - a0.x());
    std::vector<Eigen::Vector2d> points;
    const double lo = steep ? std::min(a0.y(), b.y()) : std::min(a0.x(), b.x());
    const double hi = steep ? std::max(a0.y(), b.y()) : std::max(a0.x(), b.x());
    for (int k = static_cast<int>(std::ceil(lo)); k <= static_cast<int>(std::floor(hi)); ++k) {
      const double t = steep ? (k - a0.y()) / (b.y() - a0.y()) : (k - a0.x()) / (b.x() - a0.x());
      const double truth = steep ? a0.x() + t * (b.x() - a0.x()) : a0.y() + t * (b.y() - a0.y());
      const double measured = measureEdge(image, k, truth, !steep);
      worstEdge = std::max(worstEdge, std::abs(measured - truth));
      points.push_back(steep ? Eigen::Vector2d(measured, k) : Eigen::Vector2d(k, measured));
    }
    ASSERT_GE(points.size(), 20u);
    // Total least squares line through the points.
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    const Eigen::Vector2d normal = eig.eigenvectors().col(0);
    lines[s] = Eigen::Vector3d(normal.x(), normal.y(), -normal.dot(mean));
  }
  // Corners: left-top, right-top, right-bottom, left-bottom.
  const std::array<std::array<int, 2>, 4> meet{{{0, 2}, {1, 2}, {1, 3}, {0, 3}}};
  const std::array<Eigen::Vector3d, 4> truth{{{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}}};
  double worstCorner = 0;
  for (int c = 0; c < 4; ++c) {
    const Eigen::Vector3d x = lines[meet[c][0]].cross(lines[meet[c][1]]);
    const Eigen::Vector2d corner(x.x() / x.z(), x.y() / x.z());
    worstCorner = std::max(worstCorner, (corner - project(camera_, pose, truth[c])).norm());
  }
  std::printf("tag border: worst edge error %.4f px, worst corner error %.4f px\n", worstEdge,
              worstCorner);
  RecordProperty("worst_edge_px", std::to_string(worstEdge));
  RecordProperty("worst_corner_px", std::to_string(worstCorner));
  EXPECT_LE(worstEdge, 0.02);
  EXPECT_LE(worstCorner, 0.02);
}

TEST_F(RendererTest, TagCellsAreDrawnWhereTheCodebookPutsThem) {
  // Facing the camera, each cell's centre pixel is black or white as libapriltag lays it out.
  std::string error;
  const auto book = TagCodebook::create(&error);
  ASSERT_NE(book, nullptr) << error;
  TagCells cells;
  ASSERT_EQ(book->cells(TagFamily::kTag36h11, 42, &cells), 0);
  const double size = 0.08;
  const Pose pose = poseAt(0, 0, 0.3);
  const Image image = render(oneTag(pose, TagFamily::kTag36h11, 42, size, 0.12));
  const double cell = size / 8;
  int wrong = 0;
  for (int row = 0; row < 10; ++row) {
    for (int col = 0; col < 10; ++col) {
      const Eigen::Vector3d centre((col + 0.5 - 5) * cell, (row + 0.5 - 5) * cell, 0);
      const bool dark = image.atNearest(project(camera_, pose, centre)) < 128;
      if (dark != cells.isBlack(col, row)) ++wrong;
    }
  }
  EXPECT_EQ(wrong, 0);
}

TEST_F(RendererTest, BackOfATagIsDullGreyLikeABoards) {
  const Pose pose = poseAt(0, 0, 0.3, {.yawRad = std::numbers::pi});
  const Image image = render(oneTag(pose, TagFamily::kTag36h11, 0, 0.05, 0.07));
  const Material m;
  const Light l;
  const double expected = 255.0 * m.backAlbedo * (l.ambient + l.diffuse);
  EXPECT_NEAR(image.at(960, 540), expected, 1.5);
  EXPECT_NEAR(image.at(960 + 20, 540 - 20), expected, 1.5);
}

TEST_F(RendererTest, RejectsBadTags) {
  std::vector<uint8_t> out(static_cast<std::size_t>(camera_.width) * camera_.height);
  const Pose pose = poseAt(0, 0, 0.3);
  const auto expectRefused = [&](const Scene& scene, const char* word) {
    EXPECT_EQ(dut_->render(scene, PixelFormat::kGray8, out.data(), camera_.width), -EINVAL);
    EXPECT_NE(std::string(dut_->lastError()).find(word), std::string::npos) << dut_->lastError();
  };
  expectRefused(oneTag(pose, static_cast<TagFamily>(9), 0, 0.05, 0.07), "family");
  expectRefused(oneTag(pose, TagFamily::kTag36h11, 587, 0.05, 0.07), "tagId");
  expectRefused(oneTag(pose, TagFamily::kTag36h11, 0, 0.0, 0.07), "sizeM");
  expectRefused(oneTag(pose, TagFamily::kTag36h11, 0, 0.05, 0.049), "paperM");
  // tagStandard41h12's ink reaches 9/5 of its size.
  expectRefused(oneTag(pose, TagFamily::kTagStandard41h12, 0, 0.05, 0.08), "paperM");
  EXPECT_EQ(dut_->render(oneTag(pose, TagFamily::kTagStandard41h12, 0, 0.05, 0.09),
                         PixelFormat::kGray8, out.data(), camera_.width),
            0);
  Scene scene = oneTag(pose, TagFamily::kTag36h11, 0, 0.05, 0.07);
  scene.targets[1] = scene.targets[0];
  scene.targets[2] = scene.targets[0];
  scene.targets[0].solid = 4;
  scene.targets[2].solid = 4;
  scene.count = 3;
  expectRefused(scene, "next to each other");
}

TEST_F(RendererTest, ACheckerboardAndTagsInOneFrameAreEachWhereProjected) {
  Scene scene;
  scene.count = 3;
  SceneTarget& board = scene.targets[0];
  board.id = 1;
  board.board.squareSizeM = 0.01;
  board.pose = poseAt(-0.07, -0.03, 0.4, {.rollRad = 0.1, .pitchRad = 0.2});
  scene.targets[1] =
      oneTag(poseAt(0.06, -0.04, 0.38, {.yawRad = 0.3}), TagFamily::kTag36h11, 3, 0.04, 0.06)
          .targets[0];
  scene.targets[2] =
      oneTag(poseAt(0.07, 0.05, 0.42, {.pitchRad = -0.3}), TagFamily::kTag36h11, 4, 0.04, 0.06)
          .targets[0];
  const Image image = render(scene);
  const auto found = testing::detectTags(image.pixels.data(), image.width, image.height,
                                         image.stride, TagFamily::kTag36h11);
  ASSERT_EQ(found.size(), 2u);
  for (const testing::Detection& d : found) {
    const SceneTarget& t = scene.targets[d.id == 3 ? 1 : 2];
    ASSERT_EQ(t.tag.tagId, d.id);
    std::vector<Eigen::Vector3d> corners;
    for (int k = 0; k < 4; ++k) corners.push_back(testing::tagCornerOfDetectionIndex(k, 0.04));
    const auto truth = cvProject(camera_, t.pose, corners);
    for (int k = 0; k < 4; ++k) EXPECT_LE((d.corners[k] - truth[k]).norm(), 0.2) << d.id;
  }
  // The board beside them: OpenCV finds its 9 x 6 inner corners where they project.
  const cv::Mat gray(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.pixels.data()),
                     static_cast<std::size_t>(image.stride));
  std::vector<cv::Point2f> corners;
  ASSERT_TRUE(cv::findChessboardCorners(gray, cv::Size(9, 6), corners));
  cv::cornerSubPix(gray, corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
  std::vector<Eigen::Vector3d> inner;
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 9; ++i) inner.emplace_back(i * 0.01, j * 0.01, 0.0);
  }
  const auto truth = cvProject(camera_, board.pose, inner);
  // OpenCV may list the grid from either end; compare with the nearer ordering.
  double forward = 0;
  double backward = 0;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const Eigen::Vector2d c(corners[k].x, corners[k].y);
    forward = std::max(forward, (c - truth[k]).norm());
    backward = std::max(backward, (c - truth[truth.size() - 1 - k]).norm());
  }
  EXPECT_LE(std::min(forward, backward), 0.15);
}

TEST_F(DistortedRendererTest, ATagIsDetectedWhereTheDistortionModelPutsItsCorners) {
  const double size = 0.05;
  const Pose pose = poseAt(0.16, 0.07, 0.35, {.rollRad = 0.2, .pitchRad = 0.2, .yawRad = -0.3});
  const std::vector<Eigen::Vector2d> distorted =
      cvProject(camera_, pose, {testing::tagCornerOfDetectionIndex(0, size)});
  ASSERT_GT(
      (distorted[0] - project(camera_, pose, testing::tagCornerOfDetectionIndex(0, size))).norm(),
      10.0)
      << "the test must sit where distortion matters";
  const Image image = render(oneTag(pose, TagFamily::kTag36h11, 8, size, 0.07));
  // Exact: the border's left edge (x = -size/2), bent by the lens, crosses each row where the
  // model puts it.
  std::vector<Eigen::Vector2d> curve;
  for (int k = 0; k <= 2000; ++k) {
    const double y = size * (-0.3 + 0.6 * k / 2000.0);
    curve.push_back(projectDistorted(camera_, pose, {-size / 2, y, 0}));
  }
  double worstEdge = 0;
  int rows = 0;
  for (std::size_t k = 1; k < curve.size(); ++k) {
    const Eigen::Vector2d& a = curve[k - 1];
    const Eigen::Vector2d& b = curve[k];
    for (int v = static_cast<int>(std::ceil(std::min(a.y(), b.y())));
         v < std::max(a.y(), b.y()) && a.y() != b.y(); ++v) {
      const double truth = a.x() + (b.x() - a.x()) * (v - a.y()) / (b.y() - a.y());
      worstEdge = std::max(worstEdge, std::abs(measureEdge(image, v, truth, false) - truth));
      ++rows;
    }
  }
  EXPECT_GE(rows, 20);
  EXPECT_LE(worstEdge, 0.03);
  // libapriltag fits straight lines to edges the lens bends, so its corners carry that error
  // on top of its own.
  const double worst =
      worstDetectedCornerError(image, camera_, pose, TagFamily::kTag36h11, 8, size);
  std::printf("distorted tag: worst edge error %.4f px, worst libapriltag corner error %.4f px\n",
              worstEdge, worst);
  EXPECT_LE(worst, 0.35);
}

TEST_F(RendererTest, RendersAFullHdFrameOfATagACubeAndABoard) {
  // Same run, same renderer: the cost of a tag, a cube and a board per 1080p frame (no
  // threshold: the machine's load varies; docs/BENCHMARKS.md has the figures).
  Scene board = oneBoard(poseAt(-0.02, -0.0125, 0.3, {.rollRad = 0.2, .pitchRad = 0.3}));
  Scene tag = oneTag(poseAt(0, 0, 0.3, {.rollRad = 0.2, .pitchRad = 0.3}), TagFamily::kTag36h11, 0,
                     0.05, 0.07);
  Scene cube;
  Pose cubePose = poseAt(0, 0, 0.3, {.rollRad = 0.5, .pitchRad = 0.6, .yawRad = 0.7});
  ASSERT_EQ(appendTaggedObject(cube, 1, cubeLayout("cube", TagFamily::kTag36h11, 0.05, 0.04, 0),
                               cubePose),
            0);
  std::vector<uint8_t> out(static_cast<std::size_t>(camera_.width) * camera_.height);
  const auto time = [&](const Scene& scene) {
    EXPECT_EQ(dut_->render(scene, PixelFormat::kGray8, out.data(), camera_.width), 0);
    const auto start = std::chrono::steady_clock::now();
    constexpr int kFrames = 5;
    for (int i = 0; i < kFrames; ++i) {
      EXPECT_EQ(dut_->render(scene, PixelFormat::kGray8, out.data(), camera_.width), 0);
    }
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
               .count() /
           kFrames;
  };
  const double boardMs = time(board);
  const double tagMs = time(tag);
  const double cubeMs = time(cube);
  const double emptyMs = time(Scene{});
  std::printf(
      "1920x1080 GRAY8 at 0.3 m: empty %.1f ms, board %.1f ms, tag %.1f ms (x%.2f), "
      "cube %.1f ms (x%.2f)\n",
      emptyMs, boardMs, tagMs, tagMs / boardMs, cubeMs, cubeMs / boardMs);
  RecordProperty("board_ms", std::to_string(boardMs));
  RecordProperty("tag_ms", std::to_string(tagMs));
  RecordProperty("cube_ms", std::to_string(cubeMs));
}

}  // namespace
}  // namespace edgetrack
