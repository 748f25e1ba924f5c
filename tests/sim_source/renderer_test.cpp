// SPDX-License-Identifier: Apache-2.0
// Tests of the ray-casting renderer: geometry conventions, sub-pixel edge accuracy, compositing.
#include "sim_source/renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <numbers>
#include <vector>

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
  scene.count = kMaxTargets + 1;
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

}  // namespace
}  // namespace edgetrack
