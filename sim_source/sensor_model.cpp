// SPDX-License-Identifier: Apache-2.0
// What a real sensor and lens add to a rendered frame: blur, exposure, contrast and noise.
#include "sim_source/sensor_model.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace edgetrack {
namespace {

// splitmix64: tiny, fast and good enough for noise; its sequence is fixed by the seed on every
// platform, unlike std::normal_distribution's.
struct Random {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() {
    return (static_cast<double>(next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
};

}  // namespace

bool SensorEffects::active() const {
  return readNoiseSigma > 0 || fullWellElectrons > 0 || defocusSigmaPx > 0 || motionBlurPx > 0 ||
         exposure != 1 || contrast != 1;
}

std::string SensorEffects::validate() const {
  const auto bad = [](const char* name, double v, const char* rule) {
    return fmt::format("{} must be {}, got {}", name, rule, v);
  };
  if (!(std::isfinite(readNoiseSigma) && readNoiseSigma >= 0 && readNoiseSigma <= 64))
    return bad("read_noise_sigma", readNoiseSigma, "0..64 grey levels");
  if (!(std::isfinite(fullWellElectrons) && fullWellElectrons >= 0))
    return bad("full_well_electrons", fullWellElectrons, ">= 0 (0: no shot noise)");
  if (fullWellElectrons > 0 && fullWellElectrons < 10)
    return bad("full_well_electrons", fullWellElectrons, "at least 10 or 0");
  if (!(std::isfinite(defocusSigmaPx) && defocusSigmaPx >= 0 && defocusSigmaPx <= 20))
    return bad("defocus_sigma_px", defocusSigmaPx, "0..20");
  if (!(std::isfinite(motionBlurPx) && motionBlurPx >= 0 && motionBlurPx <= 100))
    return bad("motion_blur_px", motionBlurPx, "0..100");
  if (!std::isfinite(motionBlurAngleDeg))
    return bad("motion_blur_angle_deg", motionBlurAngleDeg, "finite");
  if (!(std::isfinite(exposure) && exposure > 0 && exposure <= 10))
    return bad("exposure", exposure, "in (0, 10]");
  if (!(std::isfinite(contrast) && contrast > 0 && contrast <= 10))
    return bad("contrast", contrast, "in (0, 10]");
  return {};
}

struct SensorModel::Impl {
  cv::Mat level;    // CV_32F, 0..1
  cv::Mat blurred;  // CV_32F
  cv::Mat kernel;   // motion blur
};

SensorModel::SensorModel() : impl_(std::make_unique<Impl>()) {}
SensorModel::~SensorModel() = default;

namespace {

// The grey level the sensor reads, before noise: exposure gain, tone about mid-grey, saturation.
double toneGrey(const SensorEffects& e, float level) {
  const double grey = 255.0 * (0.5 + e.contrast * (e.exposure * level - 0.5));
  return std::clamp(grey, 0.0, 255.0);
}

}  // namespace

void SensorModel::blur(const SensorEffects& e, const uint8_t* gray, int width, int height,
                       int strideBytes) {
  const cv::Mat image(height, width, CV_8UC1, const_cast<uint8_t*>(gray),
                      static_cast<std::size_t>(strideBytes));
  Impl& s = *impl_;
  image.convertTo(s.level, CV_32F, 1.0 / 255.0);
  if (e.defocusSigmaPx > 0) {
    cv::GaussianBlur(s.level, s.blurred, cv::Size(), e.defocusSigmaPx, e.defocusSigmaPx,
                     cv::BORDER_REPLICATE);
    std::swap(s.level, s.blurred);
  }
  if (e.motionBlurPx > 0) {
    // The segment, centred on the kernel's middle, splatted bilinearly from many points so that a
    // sub-pixel length or any angle still gives the right mean.
    const double a = e.motionBlurAngleDeg * std::numbers::pi / 180.0;
    const int half = static_cast<int>(std::ceil(e.motionBlurPx / 2)) + 1;
    s.kernel = cv::Mat::zeros(2 * half + 1, 2 * half + 1, CV_32F);
    const int points = std::max(16, static_cast<int>(e.motionBlurPx * 16));
    for (int k = 0; k < points; ++k) {
      const double t = ((k + 0.5) / points - 0.5) * e.motionBlurPx;
      const double x = half + t * std::cos(a);
      const double y = half + t * std::sin(a);
      const int x0 = static_cast<int>(std::floor(x));
      const int y0 = static_cast<int>(std::floor(y));
      const double fx = x - x0;
      const double fy = y - y0;
      s.kernel.at<float>(y0, x0) += static_cast<float>((1 - fx) * (1 - fy));
      s.kernel.at<float>(y0, x0 + 1) += static_cast<float>(fx * (1 - fy));
      s.kernel.at<float>(y0 + 1, x0) += static_cast<float>((1 - fx) * fy);
      s.kernel.at<float>(y0 + 1, x0 + 1) += static_cast<float>(fx * fy);
    }
    s.kernel /= cv::sum(s.kernel)[0];
    cv::filter2D(s.level, s.blurred, CV_32F, s.kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
    std::swap(s.level, s.blurred);
  }
}

int SensorModel::apply(const SensorEffects& e, uint64_t seed, uint8_t* gray, int width, int height,
                       int strideBytes) {
  if (gray == nullptr || width <= 0 || height <= 0 || strideBytes < width) return -EINVAL;
  if (!e.validate().empty()) return -EINVAL;
  if (!e.active()) return 0;
  blur(e, gray, width, height, strideBytes);
  const Impl& s = *impl_;
  Random random{seed * 0x2545f4914f6cdd1dull + 0x1234567ull};
  const double electronsPerGrey = e.fullWellElectrons > 0 ? e.fullWellElectrons / 255.0 : 0;
  const double read2 = e.readNoiseSigma * e.readNoiseSigma;
  const bool noisy = read2 > 0 || electronsPerGrey > 0;
  double spare = 0;
  bool haveSpare = false;
  for (int v = 0; v < height; ++v) {
    const float* in = s.level.ptr<float>(v);
    uint8_t* out = gray + static_cast<std::size_t>(v) * strideBytes;
    for (int u = 0; u < width; ++u) {
      double grey = toneGrey(e, in[u]);  // the sensor saturates before it is read out
      if (noisy) {
        // Poisson shot noise as a Gaussian of variance signal (in electrons): exact enough at
        // the hundreds of electrons of a lit scene.
        const double shot2 = electronsPerGrey > 0 ? grey / electronsPerGrey : 0.0;
        double z;
        if (haveSpare) {
          z = spare;
          haveSpare = false;
        } else {
          const double r = std::sqrt(-2.0 * std::log(random.uniform()));
          const double phi = 2.0 * std::numbers::pi * random.uniform();
          z = r * std::cos(phi);
          spare = r * std::sin(phi);
          haveSpare = true;
        }
        grey += z * std::sqrt(shot2 + read2);
      }
      out[u] = static_cast<uint8_t>(std::clamp(std::lround(grey), 0l, 255l));
    }
  }
  return 0;
}

int SensorModel::expected(const SensorEffects& e, const uint8_t* gray, int width, int height,
                          int strideBytes, float* mean, double* variance) {
  if (gray == nullptr || mean == nullptr || width <= 0 || height <= 0 || strideBytes < width) {
    return -EINVAL;
  }
  if (!e.validate().empty()) return -EINVAL;
  blur(e, gray, width, height, strideBytes);
  const Impl& s = *impl_;
  const double electronsPerGrey = e.fullWellElectrons > 0 ? e.fullWellElectrons / 255.0 : 0;
  const double read2 = e.readNoiseSigma * e.readNoiseSigma;
  for (int v = 0; v < height; ++v) {
    const float* in = s.level.ptr<float>(v);
    float* m = mean + static_cast<std::size_t>(v) * width;
    double* var = variance != nullptr ? variance + static_cast<std::size_t>(v) * width : nullptr;
    for (int u = 0; u < width; ++u) {
      const double grey = toneGrey(e, in[u]);
      m[u] = static_cast<float>(grey);
      // Shot and read noise, and the 8-bit rounding's uniform error (1/12 of a level squared).
      if (var != nullptr)
        var[u] = read2 + (electronsPerGrey > 0 ? grey / electronsPerGrey : 0) + 1.0 / 12;
    }
  }
  return 0;
}

}  // namespace edgetrack
