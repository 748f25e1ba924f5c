// SPDX-License-Identifier: Apache-2.0
// Tests of fusion/extrinsics.h: the file's round trip and errors, and the mapping into the world.
#include "fusion/extrinsics.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "fusion/pose_filter.h"

namespace edgetrack {
namespace {

class ExtrinsicsFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("extrinsics_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& text) {
    const std::string path = (dir_ / "camera.yaml").string();
    std::ofstream(path) << text;
    return path;
  }

  std::filesystem::path dir_;
};

Extrinsics sampleExtrinsics() {
  Extrinsics e;
  e.cameraId = 3;
  e.worldFromCamera.positionM = Eigen::Vector3d(0.5, -1.25, 2.0);
  e.worldFromCamera.orientation =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  Matrix6d a = Matrix6d::Random();
  e.covariance = 1e-6 * a * a.transpose();
  e.date = "2026-12-22T00:00:00Z";
  e.method = "board seen by two cameras";
  return e;
}

constexpr const char* kValidFile = R"(%YAML:1.0
---
camera_id: 2
date: "2026-12-01"
method: surveyed
position_m: [ 1.0, 2.0, 3 ]
orientation_wxyz: [ 1.0, 0.0, 0.0, 0.0 ]
)";

TEST_F(ExtrinsicsFileTest, RoundTripKeepsEveryField) {
  const Extrinsics e = sampleExtrinsics();
  const std::string path = (dir_ / "out.yaml").string();
  std::string error;
  ASSERT_TRUE(saveExtrinsicsFile(path, e, &error)) << error;
  const auto back = loadExtrinsicsFile(path, &error);
  ASSERT_TRUE(back.has_value()) << error;
  EXPECT_EQ(back->cameraId, 3);
  EXPECT_EQ(back->date, e.date);
  EXPECT_EQ(back->method, e.method);
  EXPECT_LT((back->worldFromCamera.positionM - e.worldFromCamera.positionM).norm(), 1e-12);
  EXPECT_LT(rotationAngleBetween(back->worldFromCamera.orientation, e.worldFromCamera.orientation),
            1e-9);
  EXPECT_LT((back->covariance - e.covariance).cwiseAbs().maxCoeff(), 1e-18);
}

TEST_F(ExtrinsicsFileTest, CovarianceIsOptional) {
  std::string error;
  const auto e = loadExtrinsicsFile(write(kValidFile), &error);
  ASSERT_TRUE(e.has_value()) << error;
  EXPECT_EQ(e->cameraId, 2);
  EXPECT_EQ(e->method, "surveyed");
  EXPECT_EQ(e->worldFromCamera.positionM, Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(e->covariance.isZero());
}

TEST_F(ExtrinsicsFileTest, UnquotedDateIsAnErrorThatSaysToQuoteIt) {
  std::string text = kValidFile;
  text.replace(text.find("\"2026-12-01\""), 12, "2026-12-01");
  std::string error;
  EXPECT_FALSE(loadExtrinsicsFile(write(text), &error).has_value());
  EXPECT_NE(error.find("quote"), std::string::npos) << error;
}

// The camera files' guards hold for extrinsics files too (common/file_storage.h): a corrupt
// matrix size is refused before OpenCV allocates it, and text its parsers loop on is refused.
TEST_F(ExtrinsicsFileTest, CorruptInputIsRefusedBeforeFileStorageParsesIt) {
  std::string error;
  const std::string huge = std::string(kValidFile) +
                           "covariance: !!opencv-matrix\n  rows: 6\n  cols: 2000000000\n  dt: d\n"
                           "  data: [ 0 ]\n";
  EXPECT_FALSE(loadExtrinsicsFile(write(huge), &error).has_value());
  EXPECT_NE(error.find("rows and cols must be in 1..6"), std::string::npos) << error;
  EXPECT_FALSE(loadExtrinsicsFile(write(" i:zl6\n:-2\n-2\n]"), &error).has_value());
  EXPECT_NE(error.find("no key before it"), std::string::npos) << error;
}

TEST_F(ExtrinsicsFileTest, MissingFileIsAnError) {
  std::string error;
  EXPECT_FALSE(loadExtrinsicsFile((dir_ / "none.yaml").string(), &error).has_value());
  EXPECT_NE(error.find("no such file"), std::string::npos) << error;
}

TEST_F(ExtrinsicsFileTest, BadValuesNameTheKey) {
  struct Case {
    std::string from, to, key;
  };
  const Case cases[] = {
      {"camera_id: 2\n", "", "camera_id: missing"},
      {"camera_id: 2", "camera_id: 2.5", "camera_id: must be an integer"},
      {"position_m: [ 1.0, 2.0, 3 ]", "position_m: [ 1.0, 2.0 ]", "position_m: must be a list"},
      {"position_m: [ 1.0, 2.0, 3 ]", "position_m: [ 1.0, x, 3 ]", "position_m: element 1"},
      {"orientation_wxyz: [ 1.0, 0.0, 0.0, 0.0 ]", "orientation_wxyz: [ 0.9, 0.0, 0.0, 0.0 ]",
       "must be a unit quaternion"},
      {"method: surveyed", "method: surveyed\nlocation: lab", "location: unknown key"},
      {"method: surveyed",
       "method: surveyed\ncovariance: !!opencv-matrix\n  rows: 6\n  cols: 6\n  dt: d\n  data: [ "
       "-1, 0, 0, 0, 0, 0,  0, 1, 0, 0, 0, 0,  0, 0, 1, 0, 0, 0,  0, 0, 0, 1, 0, 0,  0, 0, 0, 0, "
       "1, 0,  0, 0, 0, 0, 0, 1 ]",
       "positive semi-definite"},
      {"method: surveyed",
       "method: surveyed\ncovariance: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [ "
       "1, 0, 0, 0, 1, 0, 0, 0, 1 ]",
       "covariance: must be a 6x6"},
  };
  for (const Case& c : cases) {
    std::string text = kValidFile;
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    std::string error;
    EXPECT_FALSE(loadExtrinsicsFile(write(text), &error).has_value()) << text;
    EXPECT_NE(error.find(c.key), std::string::npos) << "expected '" << c.key << "' in: " << error;
    EXPECT_NE(error.find("camera.yaml"), std::string::npos) << error;
  }
}

TEST_F(ExtrinsicsFileTest, RefusesToSaveInvalidExtrinsics) {
  Extrinsics e = sampleExtrinsics();
  e.covariance(0, 1) += 1;  // no longer symmetric
  std::string error;
  EXPECT_FALSE(saveExtrinsicsFile((dir_ / "out.yaml").string(), e, &error));
  EXPECT_NE(error.find("symmetric"), std::string::npos) << error;
}

TEST(ToWorldTest, ComposesThePoses) {
  const Extrinsics e = sampleExtrinsics();
  Pose m;
  m.positionM = Eigen::Vector3d(0.1, -0.05, 0.8);
  m.orientation =
      Eigen::Quaterniond(Eigen::AngleAxisd(-1.1, Eigen::Vector3d(0, 1, 1).normalized()));
  const PoseWithCovariance w = toWorld(e, m, Matrix6d::Zero());
  const Eigen::Vector3d pTarget(0.02, 0.03, -0.01);
  const Eigen::Vector3d expected = e.worldFromCamera.isometry() * (m.isometry() * pTarget);
  EXPECT_LT((w.pose.isometry() * pTarget - expected).norm(), 1e-12);
}

// Draws from N(0, c) with a fixed generator.
Eigen::Matrix<double, 6, 1> draw(const Matrix6d& c, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Matrix<double, 6, 1> z;
  for (int i = 0; i < 6; ++i) z[i] = n(rng);
  return Eigen::LLT<Matrix6d>(c).matrixL() * z;
}

// The propagated covariance against the spread of poses composed from perturbed inputs, with the
// perturbations applied as the header defines them.
TEST(ToWorldTest, CovarianceMatchesMonteCarlo) {
  Extrinsics e = sampleExtrinsics();
  Matrix6d ce = Matrix6d::Zero();
  ce.diagonal() << 4e-6, 1e-6, 9e-6, 4e-6, 1e-6, 2e-6;  // mm and mrad scale
  ce(0, 4) = ce(4, 0) = 1e-6;
  e.covariance = ce;
  Pose m;
  m.positionM = Eigen::Vector3d(0.2, -0.1, 1.5);  // a long lever arm: the rotation error matters
  m.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()));
  Matrix6d cm = Matrix6d::Zero();
  cm.diagonal() << 1e-6, 1e-6, 25e-6, 4e-6, 4e-6, 1e-6;
  cm(2, 3) = cm(3, 2) = 2e-6;
  const PoseWithCovariance w = toWorld(e, m, cm);

  std::mt19937_64 rng(7);
  const int n = 40000;
  Matrix6d sum = Matrix6d::Zero();
  for (int i = 0; i < n; ++i) {
    const auto de = draw(ce, rng);
    const auto dm = draw(cm, rng);
    Extrinsics ep = e;
    ep.worldFromCamera.positionM += de.head<3>();
    ep.worldFromCamera.orientation =
        quaternionFromRotationVector(de.tail<3>()) * e.worldFromCamera.orientation;
    Pose mp = m;
    mp.positionM += dm.head<3>();
    mp.orientation = quaternionFromRotationVector(dm.tail<3>()) * m.orientation;
    const PoseWithCovariance wp = toWorld(ep, mp, Matrix6d::Zero());
    Eigen::Matrix<double, 6, 1> d;
    d.head<3>() = wp.pose.positionM - w.pose.positionM;
    d.tail<3>() = rotationVectorFromQuaternion(wp.pose.orientation * w.pose.orientation.inverse());
    sum += d * d.transpose();
  }
  const Matrix6d empirical = sum / n;
  // Compare each entry on the scale of its diagonal: sampling error is about 1.5% here.
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) {
      const double scale = std::sqrt(w.covariance(r, r) * w.covariance(c, c));
      EXPECT_NEAR(empirical(r, c), w.covariance(r, c), 0.05 * scale) << r << "," << c;
    }
  }
  // Without the lever arm term the position variance would be far too small.
  EXPECT_GT(w.covariance(0, 0), 1.5 * (cm(0, 0) + ce(0, 0)));
}

}  // namespace
}  // namespace edgetrack
