// SPDX-License-Identifier: Apache-2.0
// Tests of checkerboard detection, corner ordering and pose accuracy on rendered images.
#include "tracker/checkerboard_tracker.h"

#include <malloc.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "board_image.h"
#include "sim_source/sensor_model.h"

namespace edgetrack {
namespace {

using test::boardPoseFacing;
using test::renderBoard;

constexpr double kDeg = std::numbers::pi / 180.0;
// Accuracy the brief asks of a 9x6, 5 mm board at 0.3 m on the prototype camera.
constexpr double kMaxPositionErrorM = 0.5e-3;
constexpr double kMaxAngleErrorDeg = 0.1;

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;  // timings mean nothing there
#else
constexpr bool kSanitized = false;
#endif

// findChessboardCorners allocates image-sized buffers on every call. With glibc's default
// (dynamic) mmap threshold those come from fresh mmaps and page faults cost 80-170 ms per 1080p
// frame instead of ~7 ms; keeping them on the heap is what the daemon must do too (see the
// report). Process-wide, so only the timing tests call it.
void keepLargeAllocationsOnTheHeap() {
  if (kSanitized) return;  // the sanitizer's allocator ignores mallopt
  ASSERT_EQ(mallopt(M_MMAP_THRESHOLD, 32 << 20), 1);
  ASSERT_EQ(mallopt(M_TRIM_THRESHOLD, 256 << 20), 1);
}

class CheckerboardTrackerTest : public ::testing::Test {
 protected:
  void SetUp() override { dut_ = make({}); }

  std::unique_ptr<CheckerboardTracker> make(const CheckerboardOptions& options) {
    std::string error;
    auto tracker = CheckerboardTracker::create(7, board_, options, &error);
    EXPECT_NE(tracker, nullptr) << error;
    return tracker;
  }

  TargetObservation track(const cv::Mat& image, const CameraModel& camera) {
    TargetObservation o;
    o.found = true;  // process() must overwrite every field
    o.flags = 0xffff;
    dut_->process(image, camera, o);
    return o;
  }
  TargetObservation track(const cv::Mat& image) { return track(image, camera_); }

  struct Errors {
    double positionM;
    double angleDeg;
  };
  static Errors errors(const TargetObservation& o, const Pose& truth) {
    return {(o.pose.positionM - truth.positionM).norm(),
            rotationAngleBetween(o.pose.orientation, truth.orientation) / kDeg};
  }

  // Renders, tracks and checks the pose against the truth; returns the errors.
  Errors expectAccurate(const Pose& truth, const char* what, const CameraModel& camera) {
    const cv::Mat image = renderBoard(board_, truth, camera);
    const TargetObservation o = track(image, camera);
    EXPECT_TRUE(o.found) << what << " flags " << o.flags;
    if (!o.found) return {1e9, 1e9};
    const Errors e = errors(o, truth);
    EXPECT_LT(e.positionM, kMaxPositionErrorM) << what;
    EXPECT_LT(e.angleDeg, kMaxAngleErrorDeg) << what;
    EXPECT_NE(o.flags & obsflags::kFound, 0u);
    EXPECT_EQ(o.flags & obsflags::kHighReprojection, 0u);
    EXPECT_EQ(o.cornerCount, 54);
    EXPECT_EQ(o.targetId, 7);
    EXPECT_EQ(o.kind, TargetKind::kCheckerboard);
    std::printf(
        "[  figures ] %-28s position error %.3f mm, angle error %.4f deg, rms %.3f px, "
        "%.1f ms\n",
        what, e.positionM * 1e3, e.angleDeg, o.reprojectionErrorPx, o.processingUs / 1e3);
    return e;
  }
  Errors expectAccurate(const Pose& truth, const char* what) {
    return expectAccurate(truth, what, camera_);
  }

  const BoardSpec board_{9, 6, 0.005};
  const CameraModel camera_ = CameraModel::fromVerticalFov(1920, 1080, 60.0);
  std::unique_ptr<CheckerboardTracker> dut_;
};

TEST_F(CheckerboardTrackerTest, CreateRefusesInvalidBoardOrOptions) {
  std::string error;
  EXPECT_EQ(CheckerboardTracker::create(1, BoardSpec{8, 6, 0.01}, {}, &error), nullptr);
  EXPECT_NE(error.find("180 degrees"), std::string::npos) << error;
  CheckerboardOptions options;
  options.maxReprojectionErrorPx = -1;
  EXPECT_EQ(CheckerboardTracker::create(1, board_, options, &error), nullptr);
  EXPECT_NE(error.find("maxReprojectionErrorPx"), std::string::npos) << error;
  options = {};
  options.centredProfilesBelowPx = std::nan("");
  EXPECT_EQ(CheckerboardTracker::create(1, board_, options, &error), nullptr);
  EXPECT_NE(error.find("centredProfilesBelowPx"), std::string::npos) << error;
  ASSERT_NE(dut_, nullptr);
  EXPECT_EQ(dut_->id(), 7);
  EXPECT_EQ(dut_->kind(), TargetKind::kCheckerboard);
}

TEST_F(CheckerboardTrackerTest, FacingBoardAtThirtyCentimetres) {
  expectAccurate(boardPoseFacing(board_, 0.3, {}), "facing 0.3 m");
}

TEST_F(CheckerboardTrackerTest, FacingBoardOffAxis) {
  Pose truth = boardPoseFacing(board_, 0.3, {});
  truth.positionM += Eigen::Vector3d(0.06, -0.04, 0);
  expectAccurate(truth, "facing 0.3 m off axis");
}

TEST_F(CheckerboardTrackerTest, TiltedThirtyDegrees) {
  expectAccurate(boardPoseFacing(board_, 0.3, {0, 30 * kDeg, 0}), "pitch 30 deg");
  expectAccurate(boardPoseFacing(board_, 0.3, {0, -30 * kDeg, 0}), "pitch -30 deg");
  expectAccurate(boardPoseFacing(board_, 0.3, {0, 0, 30 * kDeg}), "yaw 30 deg");
  expectAccurate(boardPoseFacing(board_, 0.3, {0, 0, -30 * kDeg}), "yaw -30 deg");
  expectAccurate(boardPoseFacing(board_, 0.3, {40 * kDeg, 30 * kDeg, 0}), "roll 40 pitch 30 deg");
}

TEST_F(CheckerboardTrackerTest, CornersAreSubPixelAndCanonical) {
  const Pose truth = boardPoseFacing(board_, 0.3, {20 * kDeg, 10 * kDeg, -15 * kDeg});
  const TargetObservation o = track(renderBoard(board_, truth, camera_));
  ASSERT_TRUE(o.found);
  double rvec[3];
  double tvec[3];
  truth.toRvecTvec(rvec, tvec);
  const cv::Matx33d k(camera_.fx, 0, camera_.cx, 0, camera_.fy, camera_.cy, 0, 0, 1);
  std::vector<cv::Point2f> expected;
  cv::projectPoints(board_.objectPoints(), cv::Vec3d(rvec), cv::Vec3d(tvec), k, cv::noArray(),
                    expected);
  const auto& corners = dut_->corners();
  ASSERT_EQ(corners.size(), expected.size());
  double sum = 0;
  double worst = 0;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const double d = cv::norm(corners[i] - expected[i]);
    sum += d;
    worst = std::max(worst, d);
  }
  const double mean = sum / static_cast<double>(corners.size());
  std::printf("[  figures ] corner error mean %.3f px, worst %.3f px\n", mean, worst);
  EXPECT_LT(mean, 0.15);
  EXPECT_LT(worst, 0.4);
}

TEST_F(CheckerboardTrackerTest, OriginStableThroughFullRoll) {
  for (double pitchDeg : {0.0, 30.0}) {
    double worstPosition = 0;
    double worstAngle = 0;
    for (int rollDeg = 0; rollDeg < 360; rollDeg += 10) {
      const Pose truth = boardPoseFacing(board_, 0.3, {rollDeg * kDeg, pitchDeg * kDeg, 0});
      const TargetObservation o = track(renderBoard(board_, truth, camera_));
      ASSERT_TRUE(o.found) << "roll " << rollDeg << " pitch " << pitchDeg;
      const Errors e = errors(o, truth);
      // A 180-degree flip would move the origin to the far corner, 45 mm away.
      EXPECT_LT(e.positionM, kMaxPositionErrorM) << "roll " << rollDeg << " pitch " << pitchDeg;
      EXPECT_LT(e.angleDeg, kMaxAngleErrorDeg) << "roll " << rollDeg << " pitch " << pitchDeg;
      worstPosition = std::max(worstPosition, e.positionM);
      worstAngle = std::max(worstAngle, e.angleDeg);
    }
    std::printf(
        "[  figures ] roll sweep at pitch %2.0f deg: worst position %.3f mm, worst angle "
        "%.4f deg\n",
        pitchDeg, worstPosition * 1e3, worstAngle);
  }
}

TEST_F(CheckerboardTrackerTest, UsesTheCameraDistortion) {
  CameraModel camera = camera_;
  camera.distortion = {-0.25, 0.08, 0.0005, -0.0003, 0.0};
  Pose truth = boardPoseFacing(board_, 0.3, {15 * kDeg, 20 * kDeg, 0});
  truth.positionM += Eigen::Vector3d(0.08, 0.05, 0);  // towards the corner, where distortion bites
  expectAccurate(truth, "distorted camera", camera);
  // Without the distortion the same image gives a measurably worse pose or a refusal.
  const TargetObservation o = track(renderBoard(board_, truth, camera), camera_);
  if (o.found) {
    EXPECT_GT(errors(o, truth).positionM, kMaxPositionErrorM);
  }
}

TEST_F(CheckerboardTrackerTest, FindsSmallFarBoardWithoutFastCheck) {
  // Squares of 7.8 px: below what FAST_CHECK accepts (~12 px), within the full search's reach.
  CheckerboardOptions options;
  options.fastCheck = false;
  dut_ = make(options);
  const Pose truth = boardPoseFacing(board_, 0.6, {0, 0, 20 * kDeg});
  const TargetObservation o = track(renderBoard(board_, truth, camera_));
  ASSERT_TRUE(o.found);
  const Errors e = errors(o, truth);
  std::printf(
      "[  figures ] 0.6 m, yaw 20 deg, no fast check: position error %.3f mm, angle error "
      "%.4f deg, %.1f ms\n",
      e.positionM * 1e3, e.angleDeg, o.processingUs / 1e3);
  EXPECT_LT(e.positionM, 4 * kMaxPositionErrorM);  // error grows with distance squared
  EXPECT_LT(e.angleDeg, 4 * kMaxAngleErrorDeg);
}

TEST_F(CheckerboardTrackerTest, FindsANoisyFarBoardWithoutFastCheck) {
  // 0.9 m (squares of 5.2 px), defocused, 3 grey levels of noise on a flat background: OpenCV's
  // search of the whole frame runs for seconds to minutes on such frames; the search
  // looks in the regions the X-junction locator finds first.
  CheckerboardOptions options;
  options.fastCheck = false;
  dut_ = make(options);
  const Pose truth = boardPoseFacing(board_, 0.9, {15 * kDeg, 8 * kDeg, -6 * kDeg});
  cv::Mat level;
  renderBoard(board_, truth, camera_).convertTo(level, CV_32F);
  cv::GaussianBlur(level, level, cv::Size(), 0.7, 0.7, cv::BORDER_REPLICATE);
  cv::Mat noise(level.size(), CV_32F);
  cv::theRNG().state = 4242;
  cv::randn(noise, 0.0, 3.0);
  level += noise;
  cv::Mat frame;
  level.convertTo(frame, CV_8U);
  const TargetObservation o = track(frame);
  ASSERT_TRUE(o.found);
  EXPECT_EQ(o.cornerCount, board_.cornerCount());
  const Errors e = errors(o, truth);
  std::printf("[  figures ] 0.9 m, noise 3, defocus 0.7: position error %.3f mm, angle %.4f deg\n",
              e.positionM * 1e3, e.angleDeg);
  // Noise-limited at 0.9 m: millimetres in depth, a fraction of a degree, never a wrong board.
  EXPECT_LT(e.positionM, 3e-3);
  EXPECT_LT(e.angleDeg, 1.0);
}

TEST_F(CheckerboardTrackerTest, FindsASteepBoardAtTheFramesEdgeWithoutFastCheck) {
  // Pitched 70 degrees with its centre near the frame's left edge (u ~ 170 px): seen from the
  // side, the squares are parallelograms 5.5 px thick whose diagonal (6 px) is shorter than
  // their sides (14 and 16 px). The locator took that diagonal for a grid step, and the grid
  // refiner's bands, sized by the sides, reached the next line: no pose at all.
  CheckerboardOptions options;
  options.fastCheck = false;
  dut_ = make(options);
  for (const double pitch : {-70.0, 70.0}) {
    Pose truth = boardPoseFacing(board_, 0.3, {0, pitch * kDeg, 0});
    truth.positionM.x() -= 0.254;
    const TargetObservation o = track(renderBoard(board_, truth, camera_));
    ASSERT_TRUE(o.found) << pitch;
    EXPECT_TRUE(o.flags & obsflags::kGridRefined) << pitch;
    const Errors e = errors(o, truth);
    std::printf(
        "[  figures ] pitch %.0f deg at the frame's edge: position error %.3f mm, angle "
        "%.4f deg\n",
        pitch, e.positionM * 1e3, e.angleDeg);
    // The test bed's target within +-70 degrees is 0.2 degree; measured 0.006-0.007.
    EXPECT_LT(e.positionM, 0.1e-3) << pitch;
    EXPECT_LT(e.angleDeg, 0.05) << pitch;
  }
}

TEST_F(CheckerboardTrackerTest, ReportsCovariance) {
  const Pose truth = boardPoseFacing(board_, 0.3, {0, 20 * kDeg, 0});
  const TargetObservation o = track(renderBoard(board_, truth, camera_));
  ASSERT_TRUE(o.found);
  ASSERT_TRUE(o.covarianceValid);
  for (int r = 0; r < 6; ++r) {
    EXPECT_GT(o.covariance[r * 6 + r], 0) << r;
    for (int c = 0; c < 6; ++c) EXPECT_DOUBLE_EQ(o.covariance[r * 6 + c], o.covariance[c * 6 + r]);
  }
  // Depth is the least certain translation for a small board, and all are sub-millimetre.
  const double sx = std::sqrt(o.covariance[0]);
  const double sz = std::sqrt(o.covariance[14]);
  EXPECT_GT(sz, sx);
  EXPECT_LT(sz, 1e-3);
  std::printf("[  figures ] sigma x %.4f mm, y %.4f mm, z %.4f mm, rot %.4f %.4f %.4f deg\n",
              sx * 1e3, std::sqrt(o.covariance[7]) * 1e3, sz * 1e3,
              std::sqrt(o.covariance[21]) / kDeg, std::sqrt(o.covariance[28]) / kDeg,
              std::sqrt(o.covariance[35]) / kDeg);
}

// Consumers fuse poses by their covariance, so it must say how far off a pose is. Under sensor
// noise (the test bed's realistic sensor: read noise 2 grey levels, a 4000 e- full well, a soft
// lens), the position error weighed by the published covariance must average ~3, chi-square of
// three dimensions, and most errors must lie inside its 95 % ellipsoid. Before the covariance
// counted the grid-refined corners' errors by their lines, the mean was ~14 and 37 % lay inside.
TEST_F(CheckerboardTrackerTest, CovarianceIsHonestUnderSensorNoise) {
  CheckerboardOptions options;
  options.fastCheck = false;  // as the test bed: boards beyond ~0.37 m
  dut_ = make(options);
  SensorEffects sensor;
  sensor.readNoiseSigma = 2.0;
  sensor.fullWellElectrons = 4000;
  sensor.defocusSigmaPx = 0.7;
  SensorModel model;
  double sum = 0;
  int inside = 0, n = 0;
  for (int k = 0; k < 40; ++k) {
    Pose truth = boardPoseFacing(board_, 0.3 + 0.05 * (k % 5),
                                 {7.0 * k * kDeg, (k % 7 - 3) * 3 * kDeg, (k % 3 - 1) * 4 * kDeg});
    truth.positionM += Eigen::Vector3d(0.004 * (k % 4) - 0.006, 0.003 * (k % 3) - 0.003, 0);
    cv::Mat image = renderBoard(board_, truth, camera_);
    ASSERT_EQ(model.apply(sensor, 100 + k, image.data, image.cols, image.rows,
                          static_cast<int>(image.step)),
              0);
    dut_->reset();
    const TargetObservation o = track(image);
    ASSERT_TRUE(o.found) << k;
    ASSERT_TRUE(o.covarianceValid) << k;
    ASSERT_TRUE(o.flags & obsflags::kGridRefined) << k;
    const Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> c(o.covariance.data());
    const Eigen::Vector3d d = o.pose.positionM - truth.positionM;
    const double nees = d.dot(c.topLeftCorner<3, 3>().ldlt().solve(d));
    sum += nees;
    inside += nees <= 7.8147 ? 1 : 0;  // chi-square, 3 dof, 95 %
    ++n;
  }
  const double mean = sum / n;
  std::printf(
      "[  figures ] position NEES over %d noisy frames: mean %.2f (3 if honest), %d inside "
      "the 95 %% ellipsoid\n",
      n, mean, inside);
  EXPECT_GT(mean, 1.5);  // not so wide as to say nothing
  EXPECT_LT(mean, 6.0);
  EXPECT_GE(inside, 32);  // 80 %
}

TEST_F(CheckerboardTrackerTest, ReportsThePlanarAmbiguity) {
  // Near, perspective tells the two planar solutions apart; far, it hardly can, so the other
  // solution fits almost as well and the ratio moves towards 1.
  CheckerboardOptions options;
  options.fastCheck = false;  // the far board's squares are below FAST_CHECK's limit
  dut_ = make(options);
  const TargetObservation nearTilted =
      track(renderBoard(board_, boardPoseFacing(board_, 0.25, {0, 35 * kDeg, 0}), camera_));
  const TargetObservation farTilted =
      track(renderBoard(board_, boardPoseFacing(board_, 0.7, {0, 15 * kDeg, 0}), camera_));
  ASSERT_TRUE(nearTilted.found);
  ASSERT_TRUE(farTilted.found);
  for (const TargetObservation* o : {&nearTilted, &farTilted}) {
    EXPECT_GT(o->ambiguity, 0.0);
    EXPECT_LE(o->ambiguity, 1.0);
    EXPECT_EQ((o->flags & obsflags::kAmbiguous) != 0, o->ambiguity > options.ambiguityRatio);
  }
  EXPECT_LT(nearTilted.ambiguity, farTilted.ambiguity);
  std::printf("[  figures ] ambiguity at 0.25 m %.4f, at 0.7 m %.4f\n", nearTilted.ambiguity,
              farTilted.ambiguity);
}

TEST_F(CheckerboardTrackerTest, RefusesPoseAboveReprojectionThreshold) {
  CheckerboardOptions options;
  options.maxReprojectionErrorPx = 1e-4;
  dut_ = make(options);
  const TargetObservation o = track(renderBoard(board_, boardPoseFacing(board_, 0.3, {}), camera_));
  EXPECT_FALSE(o.found);
  EXPECT_NE(o.flags & obsflags::kHighReprojection, 0u);
  EXPECT_EQ(o.flags & obsflags::kFound, 0u);
  EXPECT_GT(o.reprojectionErrorPx, 1e-4);
}

TEST_F(CheckerboardTrackerTest, RefusesToGuessWhenColourContrastIsTooLow) {
  CheckerboardOptions options;
  options.minColourContrast = 60;
  dut_ = make(options);
  test::BoardImageOptions faint;
  faint.black = 100;
  faint.white = 140;
  const Pose truth = boardPoseFacing(board_, 0.3, {});
  EXPECT_FALSE(track(renderBoard(board_, truth, camera_, faint)).found);
  // The same faint board passes with the default threshold, so the refusal above is the colour
  // test's, not the detector's.
  dut_ = make({});
  EXPECT_TRUE(track(renderBoard(board_, truth, camera_, faint)).found);
}

TEST_F(CheckerboardTrackerTest, NoBoardIsQuicklyNotFound) {
  cv::Mat image(camera_.height, camera_.width, CV_8UC1, cv::Scalar(120));
  cv::rectangle(image, {400, 300, 500, 300}, cv::Scalar(200), cv::FILLED);
  cv::circle(image, {1400, 600}, 150, cv::Scalar(40), cv::FILLED);
  keepLargeAllocationsOnTheHeap();
  // The first call in a process pays OpenCV's one-time initialisation; the figure printed is the
  // steady state's, best of three (a figure only: timings are asserted in benchmarks).
  EXPECT_FALSE(track(image).found);
  double bestUs = 1e12;
  for (int i = 0; i < 3; ++i) {
    const TargetObservation o = track(image);
    EXPECT_FALSE(o.found);
    EXPECT_EQ(o.flags & obsflags::kFound, 0u);
    bestUs = std::min(bestUs, o.processingUs);
  }
  std::printf("[  figures ] no board: %.1f ms\n", bestUs / 1e3);
}

TEST_F(CheckerboardTrackerTest, SteadyStateTimePerFrame) {
  keepLargeAllocationsOnTheHeap();
  const cv::Mat image = renderBoard(board_, boardPoseFacing(board_, 0.3, {0.3, 0.4, 0.2}), camera_);
  EXPECT_TRUE(track(image).found);
  double bestUs = 1e12;
  double sumUs = 0;
  constexpr int kFrames = 10;
  for (int i = 0; i < kFrames; ++i) {
    const TargetObservation o = track(image);
    EXPECT_TRUE(o.found);
    bestUs = std::min(bestUs, o.processingUs);
    sumUs += o.processingUs;
  }
  std::printf("[  figures ] board found, 1080p: best %.1f ms, mean %.1f ms\n", bestUs / 1e3,
              sumUs / kFrames / 1e3);
}

TEST_F(CheckerboardTrackerTest, DegenerateImagesAreNotFound) {
  const cv::Mat black(camera_.height, camera_.width, CV_8UC1, cv::Scalar(0));
  const cv::Mat white(camera_.height, camera_.width, CV_8UC1, cv::Scalar(255));
  cv::Mat noise(camera_.height, camera_.width, CV_8UC1);
  cv::RNG rng(42);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  for (const cv::Mat* image : {&black, &white, static_cast<const cv::Mat*>(&noise)}) {
    const TargetObservation o = track(*image);
    EXPECT_FALSE(o.found);
    EXPECT_EQ(o.flags, 0u);
    EXPECT_FALSE(o.covarianceValid);
  }
  EXPECT_FALSE(track(cv::Mat()).found);
  // Wrong pixel type: refused, not thrown.
  const cv::Mat rgb = cv::Mat::zeros(camera_.height, camera_.width, CV_8UC3);
  EXPECT_FALSE(track(rgb).found);
}

TEST_F(CheckerboardTrackerTest, BoardCutByTheImageEdgeIsNotFound) {
  Pose truth = boardPoseFacing(board_, 0.3, {});
  // The board's centre on the right edge of the image.
  truth.positionM.x() += (camera_.width - 1 - camera_.cx) / camera_.fx * 0.3;
  const TargetObservation o = track(renderBoard(board_, truth, camera_));
  EXPECT_FALSE(o.found);
}

TEST_F(CheckerboardTrackerTest, ImageSizeDifferentFromCameraIsFlagged) {
  const cv::Mat image = renderBoard(board_, boardPoseFacing(board_, 0.3, {}), camera_);
  const CameraModel other = CameraModel::fromVerticalFov(1280, 720, 60.0);
  const TargetObservation o = track(image, other);
  EXPECT_FALSE(o.found);
  EXPECT_NE(o.flags & obsflags::kCalibrationMismatch, 0u);
}

}  // namespace
}  // namespace edgetrack

namespace edgetrack {
namespace {

// A smooth path at 30 Hz: the board's centre drifts sideways and in depth while it tilts and rolls.
Pose pathPose(const BoardSpec& board, int frame) {
  const double t = frame / 30.0;
  Pose p = boardPoseFacing(board, 0.3 + 0.02 * std::sin(t),
                           {(10 + 30 * std::sin(0.7 * t)) * kDeg, 20 * std::sin(1.1 * t) * kDeg,
                            15 * std::cos(0.9 * t) * kDeg});
  p.positionM += Eigen::Vector3d(0.03 * std::sin(0.8 * t), 0.02 * std::cos(0.6 * t), 0);
  return p;
}

class CheckerboardTrackingTest : public CheckerboardTrackerTest {};

TEST_F(CheckerboardTrackingTest, TracksAfterTheFirstFrameAsAccuratelyAsFullSearch) {
  CheckerboardOptions fullOnly;
  fullOnly.trackingMode = false;
  auto full = make(fullOnly);
  double worstTracked = 0, worstFull = 0;
  for (int frame = 0; frame < 12; ++frame) {
    const Pose truth = pathPose(board_, frame);
    const cv::Mat image = renderBoard(board_, truth, camera_);
    const TargetObservation o = track(image);
    TargetObservation f;
    full->process(image, camera_, f);
    ASSERT_TRUE(o.found) << frame;
    ASSERT_TRUE(f.found) << frame;
    EXPECT_EQ((o.flags & obsflags::kTracked) != 0, frame > 0) << frame;
    EXPECT_EQ(f.flags & obsflags::kTracked, 0u);
    worstTracked = std::max(worstTracked, errors(o, truth).angleDeg);
    worstFull = std::max(worstFull, errors(f, truth).angleDeg);
    EXPECT_LT(errors(o, truth).positionM, kMaxPositionErrorM) << frame;
    EXPECT_LT(errors(o, truth).angleDeg, kMaxAngleErrorDeg) << frame;
    // The same corners, refined the same way: the two modes agree far inside the tolerance.
    EXPECT_LT((o.pose.positionM - f.pose.positionM).norm(), 0.02e-3) << frame;
    // Tracking solves no second planar solution; the full search does.
    if (frame > 0) {
      EXPECT_EQ(o.ambiguity, 0.0) << frame;
    }
    EXPECT_GT(f.ambiguity, 0.0) << frame;
  }
  std::printf("[  figures ] path of 12 frames: worst angle error tracked %.4f deg, full %.4f deg\n",
              worstTracked, worstFull);
}

TEST_F(CheckerboardTrackingTest, FallsBackToFullSearchWhenTheBoardJumps) {
  ASSERT_TRUE(track(renderBoard(board_, pathPose(board_, 0), camera_)).found);
  Pose far = pathPose(board_, 0);
  far.positionM += Eigen::Vector3d(0.05, 0.03, 0);  // ~150 px: far beyond the tracking search
  const TargetObservation o = track(renderBoard(board_, far, camera_));
  ASSERT_TRUE(o.found);
  EXPECT_EQ(o.flags & obsflags::kTracked, 0u);
  EXPECT_LT(errors(o, far).positionM, kMaxPositionErrorM);
}

TEST_F(CheckerboardTrackingTest, LosesTheBoardWhenItLeavesAndFindsItAgain) {
  ASSERT_TRUE(track(renderBoard(board_, pathPose(board_, 0), camera_)).found);
  const cv::Mat empty(camera_.height, camera_.width, CV_8UC1, cv::Scalar(120));
  EXPECT_FALSE(track(empty).found);
  const Pose truth = pathPose(board_, 5);
  const TargetObservation o = track(renderBoard(board_, truth, camera_));
  ASSERT_TRUE(o.found);
  EXPECT_EQ(o.flags & obsflags::kTracked, 0u);  // the loss reset tracking
  EXPECT_LT(errors(o, truth).positionM, kMaxPositionErrorM);
}

TEST_F(CheckerboardTrackingTest, NeverTracksABoardTurnedRoundInPlace) {
  // The same grid of lines, but rolled by 180 degrees: the lines fit, the colours do not.
  const Pose truth = boardPoseFacing(board_, 0.3, {0, 10 * kDeg, 5 * kDeg});
  ASSERT_TRUE(track(renderBoard(board_, truth, camera_)).found);
  const Pose turned = boardPoseFacing(board_, 0.3, {180 * kDeg, 10 * kDeg, 5 * kDeg});
  const TargetObservation o = track(renderBoard(board_, turned, camera_));
  ASSERT_TRUE(o.found);
  EXPECT_EQ(o.flags & obsflags::kTracked, 0u);
  EXPECT_LT(errors(o, turned).positionM, kMaxPositionErrorM);  // the origin followed the turn
}

TEST_F(CheckerboardTrackingTest, ResetForcesAFullSearch) {
  ASSERT_TRUE(track(renderBoard(board_, pathPose(board_, 0), camera_)).found);
  dut_->reset();
  const TargetObservation o = track(renderBoard(board_, pathPose(board_, 1), camera_));
  ASSERT_TRUE(o.found);
  EXPECT_EQ(o.flags & obsflags::kTracked, 0u);
}

}  // namespace
}  // namespace edgetrack

namespace edgetrack {
namespace {

class BoundedSearchTest : public CheckerboardTrackerTest {
 protected:
  // With a 1 ms budget no 1080p full search fits, so every search overruns. OpenCV's detector
  // cannot be stopped, so its late result always comes: the overrun machinery is tested on it.
  std::unique_ptr<CheckerboardTracker> makeBounded(
      double budgetMs, BoardDetector detector = BoardDetector::kOpenCv) {
    CheckerboardOptions options;
    options.searchBudgetMs = budgetMs;
    options.detector = detector;
    return make(options);
  }
  static void waitForSearch(const CheckerboardTracker& t) {
    for (int i = 0; i < 2000 && t.searchPending(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_FALSE(t.searchPending()) << "the search never finished";
  }
};

TEST_F(BoundedSearchTest, AnOverrunningSearchGivesNoPoseAndItsLateResultSeedsTheNextFrame) {
  auto dut = makeBounded(1);
  TargetObservation o;
  dut->process(renderBoard(board_, pathPose(board_, 0), camera_), camera_, o);
  EXPECT_FALSE(o.found);
  EXPECT_TRUE(o.flags & obsflags::kSearchPending);
  waitForSearch(*dut);
  // The next frame: the board moved a little; the late corners are refined on this frame.
  const Pose truth = pathPose(board_, 1);
  dut->process(renderBoard(board_, truth, camera_), camera_, o);
  ASSERT_TRUE(o.found);
  EXPECT_FALSE(o.flags & obsflags::kSearchPending);
  EXPECT_LT(errors(o, truth).positionM, kMaxPositionErrorM);
  EXPECT_LT(errors(o, truth).angleDeg, kMaxAngleErrorDeg);
  // And from there it tracks.
  const Pose next = pathPose(board_, 2);
  dut->process(renderBoard(board_, next, camera_), camera_, o);
  ASSERT_TRUE(o.found);
  EXPECT_TRUE(o.flags & obsflags::kTracked);
}

TEST_F(BoundedSearchTest, FramesDuringARunningSearchAreNotPosedAndStartNoSecondSearch) {
  auto dut = makeBounded(1);
  const cv::Mat image = renderBoard(board_, pathPose(board_, 0), camera_);
  TargetObservation o;
  dut->process(image, camera_, o);
  EXPECT_TRUE(o.flags & obsflags::kSearchPending);
  if (dut->searchPending()) {  // almost always: the search takes milliseconds
    dut->process(image, camera_, o);
    EXPECT_FALSE(o.found);
    EXPECT_TRUE(o.flags & obsflags::kSearchPending);
  }
  waitForSearch(*dut);
}

TEST_F(BoundedSearchTest, OurDetectorIsStoppedOneBudgetAfterItsFrame) {
  // A budget far under the search's cost: the frame is not posed, and the search stops by
  // itself (a search left running would keep searchPending() true for good).
  auto dut = makeBounded(0.01, BoardDetector::kSaddle);
  const cv::Mat image = renderBoard(board_, pathPose(board_, 0), camera_);
  TargetObservation o;
  for (int frame = 0; frame < 3; ++frame) {
    dut->process(image, camera_, o);
    EXPECT_FALSE(o.found);
    waitForSearch(*dut);
  }
  // Given the time, the same tracker finds the board: the stop was the budget's doing.
  auto generous = makeBounded(60000, BoardDetector::kSaddle);
  generous->process(image, camera_, o);
  EXPECT_TRUE(o.found);
}

TEST_F(BoundedSearchTest, AGenerousBudgetBehavesLikeTheSynchronousSearch) {
  auto dut = makeBounded(60000);
  const Pose truth = pathPose(board_, 3);
  TargetObservation o;
  dut->process(renderBoard(board_, truth, camera_), camera_, o);
  ASSERT_TRUE(o.found);
  EXPECT_LT(errors(o, truth).positionM, kMaxPositionErrorM);
}

TEST_F(BoundedSearchTest, DestroyingTheTrackerMidSearchDoesNotWaitForIt) {
  // Must neither hang nor crash: the worker finishes on its own state.
  for (int i = 0; i < 3; ++i) {
    auto dut = makeBounded(1);
    TargetObservation o;
    dut->process(renderBoard(board_, pathPose(board_, i), camera_), camera_, o);
  }
  SUCCEED();
}

TEST_F(BoundedSearchTest, NegativeBudgetIsRefused) {
  CheckerboardOptions options;
  options.searchBudgetMs = -1;
  std::string error;
  EXPECT_EQ(CheckerboardTracker::create(1, board_, options, &error), nullptr);
  EXPECT_NE(error.find("searchBudgetMs"), std::string::npos) << error;
}

}  // namespace
}  // namespace edgetrack

namespace edgetrack {
namespace {

// Found by the test bed's rotation preset: rolled exactly 180 degrees, off the image centre, IPPE
// once returned a rotation 34 degrees wrong that still reprojected within 0.87 px.
TEST_F(CheckerboardTrackerTest, RolledHalfATurnAnywhereInTheImage) {
  int found = 0;
  for (int gy = 0; gy < 6; ++gy) {
    for (int gx = 0; gx < 6; ++gx) {
      const double u = 200 + gx * (1520.0 / 5);
      const double v = 150 + gy * (780.0 / 5);
      Pose truth = boardPoseFacing(board_, 0.3, {180 * kDeg, 0, 0});
      truth.positionM += Eigen::Vector3d((u - camera_.cx) / camera_.fx * 0.3,
                                         (v - camera_.cy) / camera_.fy * 0.3, 0);
      dut_->reset();
      const TargetObservation o = track(renderBoard(board_, truth, camera_));
      if (!o.found) continue;
      ++found;
      EXPECT_LT(errors(o, truth).positionM, kMaxPositionErrorM) << u << " " << v;
      EXPECT_LT(errors(o, truth).angleDeg, kMaxAngleErrorDeg) << u << " " << v;
    }
  }
  EXPECT_EQ(found, 36);
}

}  // namespace
}  // namespace edgetrack
