// SPDX-License-Identifier: Apache-2.0
// Tests of loading and saving camera YAML files in OpenCV's calibration layout.
#include "tracker/camera_file.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

namespace edgetrack {
namespace {

// The pieces of an OpenCV calibration file a case may replace.
struct YamlParts {
  std::string width = "image_width: 640\n";
  std::string height = "image_height: 480\n";
  std::string cameraMatrix =
      "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 500., 0., 319.5, 0., 510., 239.5, 0., 0., 1. ]\n";
  std::string distortion =
      "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n"
      "   data: [ -0.1, 0.01, 0.001, -0.002, 0.003 ]\n";
  std::string extra = "avg_reprojection_error: 0.21\n";
};

class CameraFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("edgetrack_camera_file_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::string writeYaml(const YamlParts& p) {
    return write("camera.yaml", "%YAML:1.0\n---\ncalibration_time: \"today\"\nnframes: 20\n" +
                                    p.width + p.height + "board_width: 9\nboard_height: 6\n" +
                                    p.cameraMatrix + p.distortion + p.extra);
  }
  // Loads and expects failure; returns the message.
  std::string loadError(const std::string& path) {
    std::string error;
    EXPECT_FALSE(loadCameraFile(path, &error).has_value());
    EXPECT_NE(error.find(path), std::string::npos) << error;
    return error;
  }

  std::filesystem::path dir_;
};

TEST_F(CameraFileTest, LoadsOpenCvSampleLayout) {
  std::string error;
  const auto dut_ = loadCameraFile(writeYaml({}), &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->width, 640);
  EXPECT_EQ(dut_->height, 480);
  EXPECT_DOUBLE_EQ(dut_->fx, 500);
  EXPECT_DOUBLE_EQ(dut_->fy, 510);
  EXPECT_DOUBLE_EQ(dut_->cx, 319.5);
  EXPECT_DOUBLE_EQ(dut_->cy, 239.5);
  EXPECT_DOUBLE_EQ(dut_->distortion[0], -0.1);
  EXPECT_DOUBLE_EQ(dut_->distortion[4], 0.003);
}

TEST(CameraFileParseTest, ParsesTextAsLoadReadsAFile) {
  const std::string text =
      "image_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   rows: 3\n"
      "   cols: 3\n   dt: d\n   data: [ 500., 0., 319.5, 0., 510., 239.5, 0., 0., 1. ]\n"
      "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n"
      "   data: [ -0.1, 0.01, 0.001, -0.002, 0.003 ]\n";
  std::string error;
  const auto dut = parseCameraFile(text, "given.yaml", &error);
  ASSERT_TRUE(dut.has_value()) << error;
  EXPECT_DOUBLE_EQ(dut->fy, 510);
  EXPECT_DOUBLE_EQ(dut->distortion[4], 0.003);
  EXPECT_FALSE(parseCameraFile("image_width: [", "given.yaml", &error).has_value());
  EXPECT_NE(error.find("given.yaml"), std::string::npos) << error;
  EXPECT_FALSE(parseCameraFile(std::string(65 * 1024, ' '), "big.yaml", &error).has_value());
  EXPECT_NE(error.find("more than"), std::string::npos) << error;
}

// The pre-parse scan once stood still on a '#' straight after a separator, for ever.
TEST(CameraFileParseTest, HashAfterASeparatorEndsTheScan) {
  std::string error;
  EXPECT_FALSE(parseCameraFile("image_width: [1,#2]\n", "hash.yaml", &error).has_value());
  EXPECT_FALSE(parseCameraFile("a: 1,#\nb: {x:#1}\n", "hash.yaml", &error).has_value());
  // The token after it is still checked for range.
  EXPECT_FALSE(parseCameraFile("a: [1,#2, 99999999999]\n", "hash.yaml", &error).has_value());
  EXPECT_NE(error.find("out of range"), std::string::npos) << error;
}

// FileStorage sizes an !!opencv-matrix from its rows and cols before reading its data: a corrupt
// size once asked for 80 GB.
TEST(CameraFileParseTest, MatrixSizeIsBoundedBeforeOpenCvAllocates) {
  const auto xml = [](const std::string& cols) {
    return "<?xml version=\"1.0\"?>\n<opencv_storage>\n<image_width>640</image_width>\n"
           "<image_height>480</image_height>\n<camera_matrix type_id=\"opencv-matrix\">"
           "<rows>3</rows><cols>3</cols><dt>d</dt>\n<data>500. 0. 319.5 0. 510. 239.5 0. 0. 1."
           "</data></camera_matrix>\n<distortion_coefficients type_id=\"opencv-matrix\">"
           "<rows>5</rows><cols>" +
           cols +
           "</cols><dt>d</dt>\n<data>-0.1 0.01 0.001 -0.002 0.003</data>"
           "</distortion_coefficients>\n</opencv_storage>\n";
  };
  std::string error;
  ASSERT_TRUE(parseCameraFile(xml("1"), "ok.xml", &error).has_value()) << error;
  EXPECT_FALSE(parseCameraFile(xml("2147483647"), "big.xml", &error).has_value());
  EXPECT_NE(error.find("rows and cols must be in 1..16"), std::string::npos) << error;
  EXPECT_FALSE(parseCameraFile(xml("\xc6"), "garbled.xml", &error).has_value());
  // Beyond 32 bits FileStorage would keep the low bits (4294967297 -> 1): refused first.
  EXPECT_FALSE(parseCameraFile(xml("4294967297"), "wrapped.xml", &error).has_value());
  EXPECT_NE(error.find("out of range"), std::string::npos) << error;
  const std::string yaml =
      "image_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   rows: 3\n"
      "   cols: 3\n   dt: d\n   data: [ 500., 0., 319.5, 0., 510., 239.5, 0., 0., 1. ]\n"
      "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 100000\n   dt: d\n"
      "   data: [ -0.1, 0.01, 0.001, -0.002, 0.003 ]\n";
  EXPECT_FALSE(parseCameraFile(yaml, "big.yaml", &error).has_value());
  EXPECT_NE(error.find("rows and cols must be in 1..16"), std::string::npos) << error;
}

// FileStorage threw std::length_error on this (found by fuzzing), which once ended the program.
TEST(CameraFileParseTest, AStandardExceptionFromFileStorageIsARefusal) {
  const std::string text(
      "image_width: 640\nimage_height: 480\ncamera_name: "
      "cam0\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: "
      "[415.69219381653056, 0.0, 319.5, 0.0, 415.692193"
      "81653056, 239.5, 0.0, 0.0, 1.0]\ndistortion_model"
      ": plumb_bob\ndistortion_coefficients:\n  rows: 1\n "
      " cols: 5\n  data: [-0.1, 0.01, 0.001, -0.002, 0.0"
      "03]\nrectification_matrix:\n  rows: 3\n  cols: 3\n  "
      ":ata: [1.0, 0.0, 0.0, 0.0, 120, 0.0, 0.0, 0.0\x90"
      "\x90"
      "\x90"
      ""
      "\x90"
      "\x90"
      "\x90"
      "\x90"
      "\x90"
      "\x90"
      "\x90"
      "\x90"
      "\x90"
      "\x90"
      "\x90"
      "\x90"
      "\x90"
      "\x90"
      ", 1.0]\npaaaaaaarojection_matrIx;\n "
      " rows: 3\n  cols: 4\n  !ata: [415.69219381653\xff"
      "\xff"
      "\xff"
      "\xff"
      "0"
      "56, 0.0, 319.5, 0.0, 0.0, 415.69219381653056, 23"
      "9.5, 0.0, 0.0, 0.0, 1.0, 0.0]\n",
      558);
  std::string error;
  EXPECT_FALSE(parseCameraFile(text, "odd.yaml", &error).has_value());
  EXPECT_NE(error.find("odd.yaml"), std::string::npos) << error;
}

// OpenCV's XML parser read through a null pointer on text with NUL bytes (found by fuzzing).
TEST(CameraFileParseTest, ANulByteIsRefusedBeforeFileStorage) {
  const std::string text("<?xml version=\0\0\0\0\0\x01\x01\n<opencv_storage>\n", 39);
  std::string error;
  EXPECT_FALSE(parseCameraFile(text, "nul.xml", &error).has_value());
  EXPECT_EQ(error, "nul.xml:1: a NUL byte: not a text file");
  EXPECT_FALSE(parseCameraFile(std::string("a: 1\nb: \0\n", 10), "nul.yaml", &error));
  EXPECT_EQ(error, "nul.yaml:2: a NUL byte: not a text file");
}

// OpenCV's YAML parser looped for ever on "---" inside a line after an indented key (found by
// fuzzing): refused before FileStorage sees it. A document start stays allowed.
TEST(CameraFileParseTest, DashesInsideALineAreRefusedBeforeFileStorage) {
  std::string error;
  EXPECT_FALSE(parseCameraFile("%YAML:1.0\n c:l\no---s\n.", "dashes.yaml", &error).has_value());
  EXPECT_EQ(error, "dashes.yaml:3: \"---\" inside a line");
  EXPECT_FALSE(parseCameraFile("%\n c:l\no---s\n.", "dashes.yaml", &error).has_value());
  EXPECT_NE(error.find("inside a line"), std::string::npos) << error;
  EXPECT_FALSE(parseCameraFile("%YAML:1.0\n---\nimage_width: 640\n", "doc.yaml", &error));
  EXPECT_EQ(error.find("inside a line"), std::string::npos) << error;
}

// OpenCV's YAML parser looped for ever on an empty key after an indented first key (found by
// fuzzing).
TEST(CameraFileParseTest, AnEmptyKeyIsRefusedBeforeFileStorage) {
  std::string error;
  for (const char* text : {" i:zl6\n:-2\n-2\n]", " i:zl6\n:x\n-2\n", "a: 1\n  : 2\n"}) {
    EXPECT_FALSE(parseCameraFile(text, "empty.yaml", &error).has_value()) << text;
    EXPECT_NE(error.find("no key before it"), std::string::npos) << text << ": " << error;
  }
}

// OpenCV's XML parser read through a null pointer on an unterminated processing instruction
// inside an element (found by fuzzing): only the declaration may be one.
TEST(CameraFileParseTest, OnlyTheXmlDeclarationIsAProcessingInstruction) {
  std::string error;
  const std::string head = "<?xml version=\"1.0\"?>\n<opencv_storage>\n";
  EXPECT_FALSE(parseCameraFile(head + "<image_width>6<?xml version4=", "pi.xml", &error));
  EXPECT_EQ(error, "pi.xml:3: \"<?\" other than the XML declaration");
  EXPECT_FALSE(
      parseCameraFile(head + "<image_width>6</image_width></opencv_storage>\n", "ok.xml", &error));
  EXPECT_EQ(error.find("declaration"), std::string::npos) << error;
}

TEST_F(CameraFileTest, RoundTripsThroughSave) {
  CameraModel model = CameraModel::fromVerticalFov(1920, 1080, 60.0);
  model.fx += 1.25;
  model.cx = 955.125;
  model.distortion = {-0.12, 0.034, 0.0005, -0.0007, -0.01};
  const std::string path = (dir_ / "saved.yaml").string();
  std::string error;
  ASSERT_TRUE(saveCameraFile(path, model, 0.187, &error)) << error;
  const auto dut_ = loadCameraFile(path, &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->width, model.width);
  EXPECT_EQ(dut_->height, model.height);
  EXPECT_DOUBLE_EQ(dut_->fx, model.fx);
  EXPECT_DOUBLE_EQ(dut_->fy, model.fy);
  EXPECT_DOUBLE_EQ(dut_->cx, model.cx);
  EXPECT_DOUBLE_EQ(dut_->cy, model.cy);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(dut_->distortion[i], model.distortion[i]);
}

TEST_F(CameraFileTest, AcceptsDistortionVectorShapes) {
  YamlParts p;
  p.distortion =
      "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 4\n   dt: d\n"
      "   data: [ -0.1, 0.01, 0.001, -0.002 ]\n";
  std::string error;
  auto dut_ = loadCameraFile(writeYaml(p), &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_DOUBLE_EQ(dut_->distortion[3], -0.002);
  EXPECT_DOUBLE_EQ(dut_->distortion[4], 0.0);  // missing k3

  p.distortion =
      "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: f\n"
      "   data: [ -0.5, 0.25, 0., 0., 0.125 ]\n";
  dut_ = loadCameraFile(writeYaml(p), &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_DOUBLE_EQ(dut_->distortion[4], 0.125);

  p.distortion =
      "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 8\n   dt: d\n"
      "   data: [ -0.1, 0.01, 0.001, -0.002, 0.003, 0., 0., 0. ]\n";
  dut_ = loadCameraFile(writeYaml(p), &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_DOUBLE_EQ(dut_->distortion[4], 0.003);
}

TEST_F(CameraFileTest, RefusesRationalModelCoefficients) {
  YamlParts p;
  p.distortion =
      "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 8\n   dt: d\n"
      "   data: [ -0.1, 0.01, 0.001, -0.002, 0.003, 0.2, 0., 0. ]\n";
  const std::string e = loadError(writeYaml(p));
  EXPECT_NE(e.find("distortion_coefficients: coefficient 5"), std::string::npos) << e;
}

TEST_F(CameraFileTest, RefusesMissingFile) {
  const std::string e = loadError((dir_ / "nope.yaml").string());
  EXPECT_NE(e.find("no such file"), std::string::npos) << e;
}

TEST_F(CameraFileTest, RefusesNonYaml) {
  const std::string e = loadError(write("camera.yaml", "{{{ this: is [not yaml\n\x01\x02"));
  EXPECT_NE(e.find("camera.yaml"), std::string::npos) << e;
}

TEST_F(CameraFileTest, RefusesEmptyFile) { loadError(write("camera.yaml", "")); }

TEST_F(CameraFileTest, RefusesNegativeFocalLengthWithExactMessage) {
  YamlParts p;
  p.cameraMatrix =
      "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ -3., 0., 319.5, 0., 510., 239.5, 0., 0., 1. ]\n";
  const std::string path = writeYaml(p);
  EXPECT_EQ(loadError(path), path + ": camera_matrix: fx must be > 0, got -3");
}

TEST_F(CameraFileTest, RefusesWrongMatrixSize) {
  YamlParts p;
  p.cameraMatrix =
      "camera_matrix: !!opencv-matrix\n   rows: 2\n   cols: 3\n   dt: d\n"
      "   data: [ 500., 0., 319.5, 0., 510., 239.5 ]\n";
  const std::string e = loadError(writeYaml(p));
  EXPECT_NE(e.find("camera_matrix: must be 3x3, got 2x3"), std::string::npos) << e;
}

TEST_F(CameraFileTest, RefusesNan) {
  YamlParts p;
  p.cameraMatrix =
      "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 500., 0., .Nan, 0., 510., 239.5, 0., 0., 1. ]\n";
  const std::string e = loadError(writeYaml(p));
  EXPECT_NE(e.find("camera_matrix: element (0, 2) must be finite"), std::string::npos) << e;
}

TEST_F(CameraFileTest, RefusesNanDistortion) {
  YamlParts p;
  p.distortion =
      "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n"
      "   data: [ -0.1, .Nan, 0.001, -0.002, 0.003 ]\n";
  const std::string e = loadError(writeYaml(p));
  EXPECT_NE(e.find("distortion_coefficients: element (1, 0) must be finite"), std::string::npos)
      << e;
}

TEST_F(CameraFileTest, RefusesWrongDistortionSize) {
  YamlParts p;
  p.distortion =
      "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 3\n   dt: d\n"
      "   data: [ -0.1, 0.01, 0.001 ]\n";
  const std::string e = loadError(writeYaml(p));
  EXPECT_NE(e.find("distortion_coefficients: must be a vector"), std::string::npos) << e;
}

TEST_F(CameraFileTest, RefusesMissingKeys) {
  YamlParts p;
  p.cameraMatrix.clear();
  EXPECT_NE(loadError(writeYaml(p)).find("camera_matrix: missing"), std::string::npos);
  p = {};
  p.distortion.clear();
  EXPECT_NE(loadError(writeYaml(p)).find("distortion_coefficients: missing"), std::string::npos);
  p = {};
  p.width.clear();
  EXPECT_NE(loadError(writeYaml(p)).find("image_width: missing"), std::string::npos);
  p = {};
  p.height = "image_height: 480.5\n";
  EXPECT_NE(loadError(writeYaml(p)).find("image_height: must be an integer"), std::string::npos);
}

TEST_F(CameraFileTest, RefusesMatrixThatIsNotAnOpenCvMatrix) {
  YamlParts p;
  p.cameraMatrix = "camera_matrix: [ 500., 0., 319.5, 0., 510., 239.5, 0., 0., 1. ]\n";
  const std::string e = loadError(writeYaml(p));
  EXPECT_NE(e.find("camera_matrix"), std::string::npos) << e;
}

TEST_F(CameraFileTest, RefusesSkewAndPrincipalPointOutsideImage) {
  YamlParts p;
  p.cameraMatrix =
      "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 500., 2., 319.5, 0., 510., 239.5, 0., 0., 1. ]\n";
  EXPECT_NE(loadError(writeYaml(p)).find("camera_matrix: skew"), std::string::npos);
  p.cameraMatrix =
      "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 500., 0., 719.5, 0., 510., 239.5, 0., 0., 1. ]\n";
  EXPECT_NE(loadError(writeYaml(p)).find("cx must lie inside the image"), std::string::npos);
}

// ROS's camera_calibration writes this layout (ost.yaml): no %YAML line, no !!opencv-matrix.
constexpr const char* kRosCameraInfo = R"(image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [502.13, 0.0, 318.42,
         0.0, 503.71, 241.27,
         0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.1023, 0.0871, 0.0012, -0.0007, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0,
         0.0, 1.0, 0.0,
         0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [480.31, 0.0, 317.94, 0.0,
         0.0, 489.12, 240.63, 0.0,
         0.0, 0.0, 1.0, 0.0]
)";

TEST_F(CameraFileTest, LoadsRosCameraInfoLayout) {
  std::string error;
  const auto dut_ = loadCameraFile(write("ost.yaml", kRosCameraInfo), &error);
  ASSERT_TRUE(dut_.has_value()) << error;
  EXPECT_EQ(dut_->width, 640);
  EXPECT_EQ(dut_->height, 480);
  EXPECT_DOUBLE_EQ(dut_->fx, 502.13);  // the raw camera matrix, not the projection's
  EXPECT_DOUBLE_EQ(dut_->fy, 503.71);
  EXPECT_DOUBLE_EQ(dut_->cx, 318.42);
  EXPECT_DOUBLE_EQ(dut_->cy, 241.27);
  EXPECT_DOUBLE_EQ(dut_->distortion[0], -0.1023);
  EXPECT_DOUBLE_EQ(dut_->distortion[1], 0.0871);
  EXPECT_DOUBLE_EQ(dut_->distortion[2], 0.0012);
  EXPECT_DOUBLE_EQ(dut_->distortion[3], -0.0007);
  EXPECT_DOUBLE_EQ(dut_->distortion[4], 0.0);
}

TEST_F(CameraFileTest, RefusesRosModelsOtherThanPlumbBob) {
  std::string text = kRosCameraInfo;
  text.replace(text.find("plumb_bob"), 9, "rational_polynomial");
  const std::string rational = loadError(write("ost.yaml", text));
  EXPECT_NE(rational.find("distortion_model: only plumb_bob"), std::string::npos) << rational;
  EXPECT_NE(rational.find("rational_polynomial"), std::string::npos) << rational;
  text = kRosCameraInfo;
  text.erase(text.find("distortion_model: plumb_bob\n"), 28);
  const std::string none = loadError(write("ost.yaml", text));
  EXPECT_NE(none.find("distortion_model: missing"), std::string::npos) << none;
  text = kRosCameraInfo;
  text.replace(text.find("  cols: 5"), 9, "  cols: 4");
  const std::string count = loadError(write("ost.yaml", text));
  EXPECT_NE(count.find("distortion_coefficients.data"), std::string::npos) << count;
}

// FileStorage parses flow nesting recursively: 33,125 `[` overflow its stack.
TEST_F(CameraFileTest, RefusesDeepNestingBeforeParsing) {
  const std::string flow =
      loadError(write("camera.yaml", "%YAML:1.0\na: " + std::string(33125, '[')));
  EXPECT_NE(flow.find("camera.yaml:2: [ and { nested more than 32 deep"), std::string::npos)
      << flow;
  std::string block = "a:\n";
  for (int i = 0; i < 100; ++i) block += "- ";
  const std::string blocks = loadError(write("camera.yaml", block + "1\n"));
  EXPECT_NE(blocks.find("camera.yaml:2: indented or nested more than 128"), std::string::npos)
      << blocks;
  // Brackets in quoted strings and comments are text.
  YamlParts p;
  p.extra = "note: \"" + std::string(100, '[') + "\" # " + std::string(100, '{') + "\n";
  std::string error;
  EXPECT_TRUE(loadCameraFile(writeYaml(p), &error).has_value()) << error;
}

TEST_F(CameraFileTest, RefusesWhatIsNotASmallRegularFile) {
  EXPECT_NE(loadError("/dev/zero").find("is a device"), std::string::npos);
  EXPECT_NE(loadError(dir_.string()).find("is a directory"), std::string::npos);
  const std::string fifo = (dir_ / "fifo.yaml").string();
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(loadError(fifo).find("is a FIFO"), std::string::npos);
  YamlParts p;
  p.extra = "# " + std::string(70000, 'x') + "\n";
  EXPECT_NE(loadError(writeYaml(p)).find("bytes allowed"), std::string::npos);
}

// FileStorage keeps the low 32 bits of a larger integer: 2^32 + 640 would read as 640.
TEST_F(CameraFileTest, RefusesIntegersBeyond32Bits) {
  YamlParts p;
  p.width = "image_width: 4294967936\n";
  const std::string e = loadError(writeYaml(p));
  EXPECT_NE(e.find("camera.yaml:5: integer 4294967936 is out of range"), std::string::npos) << e;
  p = {};
  p.cameraMatrix =
      "camera_matrix: !!opencv-matrix\n   rows: 4294967299\n   cols: 3\n   dt: d\n"
      "   data: [ 500., 0., 319.5, 0., 510., 239.5, 0., 0., 1. ]\n";
  EXPECT_NE(loadError(writeYaml(p)).find("out of range"), std::string::npos);
}

// dt u reads each value as a byte: fx 500 would become 255.
TEST_F(CameraFileTest, RefusesAMatrixThatIsNotFloatingPoint) {
  YamlParts p;
  p.cameraMatrix =
      "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: u\n"
      "   data: [ 500, 0, 200, 0, 510, 200, 0, 0, 1 ]\n";
  const std::string e = loadError(writeYaml(p));
  EXPECT_NE(e.find("camera_matrix: dt must be d or f"), std::string::npos) << e;
}

// FileStorage takes the last of two equal keys without a word.
TEST_F(CameraFileTest, RefusesATopLevelKeyGivenTwice) {
  YamlParts p;
  p.extra = "image_width: 1280\n";
  const std::string e = loadError(writeYaml(p));
  EXPECT_NE(e.find("key image_width given twice (first on line 5)"), std::string::npos) << e;
}

TEST_F(CameraFileTest, RosLayoutRoundTripsThroughSave) {
  CameraModel model = CameraModel::fromVerticalFov(1280, 720, 55.0);
  model.fx += 0.375;
  model.cy = 361.0625;
  model.distortion = {-0.21, 0.047, 0.00031, -0.00052, 1e-05};
  const std::string path = (dir_ / "ost.yaml").string();
  std::string error;
  ASSERT_TRUE(saveRosCameraFile(path, model, "left_cam", &error)) << error;
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.rfind("image_width: 1280\n", 0), 0u) << text;  // no %YAML line, as ROS writes
  EXPECT_NE(text.find("camera_name: left_cam\n"), std::string::npos) << text;
  EXPECT_NE(text.find("distortion_model: plumb_bob\n"), std::string::npos) << text;
  const auto dut_ = loadCameraFile(path, &error);
  ASSERT_TRUE(dut_.has_value()) << error << "\n" << text;
  EXPECT_EQ(dut_->width, 1280);
  EXPECT_EQ(dut_->height, 720);
  EXPECT_EQ(dut_->fx, model.fx);  // exact: the shortest text that reads back the same
  EXPECT_EQ(dut_->fy, model.fy);
  EXPECT_EQ(dut_->cx, model.cx);
  EXPECT_EQ(dut_->cy, model.cy);
  EXPECT_EQ(dut_->distortion, model.distortion);
  EXPECT_FALSE(saveRosCameraFile(path, model, "left cam: x", &error));
  EXPECT_NE(error.find("camera name"), std::string::npos) << error;
  model.fx = -1;
  EXPECT_FALSE(saveRosCameraFile(path, model, "left_cam", &error));
}

TEST_F(CameraFileTest, SaveRefusesInvalidModelAndUnwritablePath) {
  CameraModel model = CameraModel::fromVerticalFov(640, 480, 60.0);
  std::string error;
  EXPECT_FALSE(saveCameraFile((dir_ / "missing_dir" / "c.yaml").string(), model, 0.1, &error));
  EXPECT_NE(error.find("missing_dir"), std::string::npos) << error;
  model.fx = -1;
  error.clear();
  EXPECT_FALSE(saveCameraFile((dir_ / "c.yaml").string(), model, 0.1, &error));
  EXPECT_NE(error.find("fx"), std::string::npos) << error;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "c.yaml"));
}

}  // namespace
}  // namespace edgetrack
