// SPDX-License-Identifier: Apache-2.0
// Tests of reading still images: corrupt and truncated JPEGs are refused, not half-decoded.
#include "apps/common/image_file.h"

#include <turbojpeg.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

constexpr int kW = 160, kH = 120;

// Squares and a gradient: enough detail that most of the file is entropy-coded data.
std::vector<uint8_t> grayImage() {
  std::vector<uint8_t> px(kW * kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      px[y * kW + x] = static_cast<uint8_t>(((x / 10 + y / 10) % 2) != 0 ? 200 - x / 2 : 30 + y);
  return px;
}

// A colour (YCbCr 4:2:0) JPEG of the grey picture, as a phone or a webcam writes.
std::vector<uint8_t> encode(const std::vector<uint8_t>& gray) {
  std::vector<uint8_t> rgb;
  for (const uint8_t v : gray) rgb.insert(rgb.end(), {v, v, v});
  tjhandle h = tjInitCompress();
  unsigned char* out = nullptr;
  unsigned long size = 0;
  EXPECT_EQ(tjCompress2(h, rgb.data(), kW, kW * 3, kH, TJPF_RGB, &out, &size, TJSAMP_420, 90, 0),
            0);
  std::vector<uint8_t> jpeg(out, out + size);
  tjFree(out);
  tjDestroy(h);
  return jpeg;
}

// True when libjpeg reports an error or a warning for `jpeg` (decoding to the end regardless).
bool libjpegComplains(const std::vector<uint8_t>& jpeg) {
  tjhandle h = tjInitDecompress();
  std::vector<uint8_t> out(kW * kH);
  int w = 0, hgt = 0, ss = 0, cs = 0;
  bool complains = tjDecompressHeader3(h, jpeg.data(), jpeg.size(), &w, &hgt, &ss, &cs) != 0 ||
                   w != kW || hgt != kH;
  if (!complains) {
    complains =
        tjDecompress2(h, jpeg.data(), jpeg.size(), out.data(), kW, kW, kH, TJPF_GRAY, 0) != 0;
  }
  tjDestroy(h);
  return complains;
}

class ImageFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    jpeg_ = MjpegDecoder::create(&error);
    ASSERT_NE(jpeg_, nullptr) << error;
    dir_ = std::filesystem::temp_directory_path() /
           ("edgetrack_image_file_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Writes `bytes` as a .jpg and reads it back; *error is empty when it was accepted.
  cv::Mat readBack(const std::vector<uint8_t>& bytes, std::string* error) {
    const std::string path = (dir_ / "image.jpg").string();
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()),
               static_cast<std::streamsize>(bytes.size()));
    error->clear();
    return readGrayImage(path, *jpeg_, error);
  }

  std::unique_ptr<MjpegDecoder> jpeg_;
  std::filesystem::path dir_;
};

TEST_F(ImageFileTest, DecodesAGoodJpegToGrey) {
  const std::vector<uint8_t> px = grayImage();
  std::string error;
  const cv::Mat dut_ = readBack(encode(px), &error);
  ASSERT_FALSE(dut_.empty()) << error;
  EXPECT_EQ(dut_.cols, kW);
  EXPECT_EQ(dut_.rows, kH);
  EXPECT_EQ(dut_.type(), CV_8UC1);
  int worst = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      worst = std::max(worst, std::abs(dut_.at<uint8_t>(y, x) - px[y * kW + x]));
  EXPECT_LE(worst, 40);  // JPEG at quality 90 on hard edges
}

TEST_F(ImageFileTest, RefusesEveryTruncatedJpeg) {
  const std::vector<uint8_t> good = encode(grayImage());
  for (int tenth = 1; tenth < 10; ++tenth) {
    const std::vector<uint8_t> cut(good.begin(), good.begin() + good.size() * tenth / 10);
    std::string error;
    EXPECT_TRUE(readBack(cut, &error).empty()) << "cut at " << tenth << "/10";
    EXPECT_NE(error.find("cannot decode"), std::string::npos) << error;
  }
}

// Every bit flip that libjpeg notices (an error, or a warning such as "Corrupt JPEG data") is
// refused; OpenCV's imread passes most of them on as good pictures.
TEST_F(ImageFileTest, RefusesEveryBitFlipLibjpegComplainsAbout) {
  const std::vector<uint8_t> good = encode(grayImage());
  // The entropy-coded data: after the start-of-scan segment, before the end-of-image marker.
  std::size_t sos = 2;
  while (sos + 3 < good.size() && !(good[sos] == 0xFF && good[sos + 1] == 0xDA)) ++sos;
  ASSERT_LT(sos + 3, good.size());
  const std::size_t begin = sos + 2 + (std::size_t{good[sos + 2]} << 8 | good[sos + 3]);
  const std::size_t length = good.size() - 2 - begin;
  int complained = 0;
  for (int i = 1; i <= 99; ++i) {
    std::vector<uint8_t> bad = good;
    const std::size_t at = begin + length * static_cast<std::size_t>(i) / 100;
    bad[at] ^= static_cast<uint8_t>(1u << (i % 8));
    if (!libjpegComplains(bad)) continue;
    ++complained;
    std::string error;
    EXPECT_TRUE(readBack(bad, &error).empty()) << "bit " << i % 8 << " of byte " << at;
    EXPECT_NE(error.find("cannot decode"), std::string::npos) << error;
  }
  // About a quarter of these flips break the Huffman codes; the rest decode to other, valid
  // coefficients, which no decoder can tell from the picture (JPEG carries no checksum).
  EXPECT_GE(complained, 20);
}

TEST_F(ImageFileTest, OtherFormatsAndNonImagesStillGoThroughOpenCv) {
  std::string error;
  const std::string pgm = (dir_ / "image.pgm").string();
  std::ofstream(pgm, std::ios::binary) << "P5\n4 2\n255\n" << std::string(8, '\x80');
  const cv::Mat dut_ = readGrayImage(pgm, *jpeg_, &error);
  ASSERT_FALSE(dut_.empty()) << error;
  EXPECT_EQ(dut_.cols, 4);
  EXPECT_EQ(dut_.at<uint8_t>(1, 3), 0x80);
  const std::string text = (dir_ / "text.png").string();
  std::ofstream(text) << "not an image\n";
  EXPECT_TRUE(readGrayImage(text, *jpeg_, &error).empty());
  EXPECT_EQ(error, "cannot read or decode as an image");
  EXPECT_TRUE(readGrayImage((dir_ / "none.jpg").string(), *jpeg_, &error).empty());
  EXPECT_EQ(error, "no such file");
  EXPECT_TRUE(readGrayImage(dir_.string(), *jpeg_, &error).empty());
  EXPECT_EQ(error, "is a directory");
}

}  // namespace
}  // namespace edgetrack
