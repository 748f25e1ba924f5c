// SPDX-License-Identifier: Apache-2.0
// Tests of the MJPEG-to-gray decoder on JPEGs made here with libturbojpeg's encoder.
#include "capture/mjpeg_decoder.h"

#include <turbojpeg.h>

#include <cerrno>
#include <cstdlib>
#include <vector>

#include <gtest/gtest.h>

namespace edgetrack {
namespace {

constexpr int kW = 64, kH = 48;

// A gradient with a bright square: smooth enough that JPEG at quality 95 stays within a few
// grey levels.
std::vector<uint8_t> grayImage() {
  std::vector<uint8_t> px(kW * kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      px[y * kW + x] = static_cast<uint8_t>((x > 20 && x < 40 && y > 10 && y < 30) ? 230 : 2 * x);
  return px;
}

// Encodes the gray image as an RGB (YCbCr 4:2:2) JPEG, like a webcam's MJPEG, or as gray.
std::vector<uint8_t> encode(const std::vector<uint8_t>& gray, bool color) {
  tjhandle h = tjInitCompress();
  std::vector<uint8_t> rgb;
  const uint8_t* src = gray.data();
  int pf = TJPF_GRAY, ss = TJSAMP_GRAY, pitch = kW;
  if (color) {
    for (uint8_t v : gray) rgb.insert(rgb.end(), {v, v, v});
    src = rgb.data();
    pf = TJPF_RGB;
    ss = TJSAMP_422;
    pitch = kW * 3;
  }
  unsigned char* out = nullptr;
  unsigned long size = 0;
  EXPECT_EQ(tjCompress2(h, src, kW, pitch, kH, pf, &out, &size, ss, 95, 0), 0);
  std::vector<uint8_t> jpeg(out, out + size);
  tjFree(out);
  tjDestroy(h);
  return jpeg;
}

class MjpegDecoderTest : public ::testing::TestWithParam<bool> {
 protected:
  void SetUp() override {
    std::string error;
    dut_ = MjpegDecoder::create(&error);
    ASSERT_NE(dut_, nullptr) << error;
  }
  std::unique_ptr<MjpegDecoder> dut_;
};

TEST_P(MjpegDecoderTest, DecodesToGrayIntoTheCallersStridedBuffer) {
  const auto gray = grayImage();
  const auto jpeg = encode(gray, GetParam());
  const int stride = kW + 16;
  std::vector<uint8_t> out(stride * kH, 0x5a);
  ASSERT_EQ(dut_->decodeToGray(jpeg.data(), jpeg.size(), out.data(), kW, kH, stride), 0);
  int worst = 0;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x)
      worst = std::max(worst, std::abs(out[y * stride + x] - gray[y * kW + x]));
    for (int x = kW; x < stride; ++x) ASSERT_EQ(out[y * stride + x], 0x5a) << "wrote past a row";
  }
  EXPECT_LE(worst, 8);
}

TEST_P(MjpegDecoderTest, TruncatedJpegIsRefused) {
  const auto jpeg = encode(grayImage(), GetParam());
  std::vector<uint8_t> out(kW * kH);
  EXPECT_EQ(dut_->decodeToGray(jpeg.data(), jpeg.size() / 2, out.data(), kW, kH, kW), -EBADMSG);
}

TEST_P(MjpegDecoderTest, CorruptScanDataIsRefused) {
  auto jpeg = encode(grayImage(), GetParam());
  // Keep the headers, overwrite the entropy-coded data with markers that cannot appear there.
  for (std::size_t i = jpeg.size() / 2; i + 2 < jpeg.size(); i += 2) {
    jpeg[i] = 0xff;
    jpeg[i + 1] = 0xd8;
  }
  std::vector<uint8_t> out(kW * kH);
  EXPECT_EQ(dut_->decodeToGray(jpeg.data(), jpeg.size(), out.data(), kW, kH, kW), -EBADMSG);
}

TEST_P(MjpegDecoderTest, WrongSizeIsRefusedWithoutWriting) {
  const auto jpeg = encode(grayImage(), GetParam());
  std::vector<uint8_t> out(kW * kH, 7);
  EXPECT_EQ(dut_->decodeToGray(jpeg.data(), jpeg.size(), out.data(), kW / 2, kH, kW), -EINVAL);
  EXPECT_EQ(out[0], 7);
  int w = 0, h = 0;
  ASSERT_EQ(dut_->peekSize(jpeg.data(), jpeg.size(), &w, &h), 0);
  EXPECT_EQ(w, kW);
  EXPECT_EQ(h, kH);
}

INSTANTIATE_TEST_SUITE_P(Jpeg, MjpegDecoderTest, ::testing::Values(false, true),
                         [](const auto& p) { return p.param ? "Color422" : "Gray"; });

TEST(MjpegDecoderGarbageTest, NotAJpegIsRefused) {
  std::string error;
  auto dut_ = MjpegDecoder::create(&error);
  ASSERT_NE(dut_, nullptr);
  std::vector<uint8_t> junk(1000, 0x42), out(kW * kH);
  EXPECT_EQ(dut_->decodeToGray(junk.data(), junk.size(), out.data(), kW, kH, kW), -EBADMSG);
  EXPECT_EQ(dut_->decodeToGray(nullptr, 0, out.data(), kW, kH, kW), -EBADMSG);
}

}  // namespace
}  // namespace edgetrack
