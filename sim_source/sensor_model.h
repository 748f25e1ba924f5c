// SPDX-License-Identifier: Apache-2.0
// What a real sensor and lens add to a rendered frame: blur, exposure, contrast and noise.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace edgetrack {

/// The image-space effects applied to a rendered gray frame, in the order light meets them:
/// defocus, motion blur, exposure and contrast, then shot and read noise, then 8-bit rounding.
/// All zero (the defaults, with exposure = contrast = 1) leaves the frame exactly as rendered.
/// Lens distortion, lighting and background clutter are the renderer's (CameraModel, Light,
/// Background): they change the geometry, not the pixels after the fact.
struct SensorEffects {
  double readNoiseSigma = 0;      ///< grey levels (of 255): Gaussian read noise, any signal
  double fullWellElectrons = 0;   ///< electrons that make grey 255: Poisson shot noise; 0 = none
  double defocusSigmaPx = 0;      ///< defocus as a Gaussian point spread function, sigma in px
  double motionBlurPx = 0;        ///< length of uniform image motion during the exposure, px
  double motionBlurAngleDeg = 0;  ///< its direction in the image, degrees from +u towards +v
  double exposure = 1;            ///< gain on the rendered radiance
  double contrast = 1;            ///< tone scale about mid-grey, after the exposure gain

  /// true when apply() would change a frame.
  bool active() const;
  /// Empty if usable, else the first bad field ("read_noise_sigma must be >= 0, got -1").
  std::string validate() const;
};

/// Applies SensorEffects to gray frames. Motion blur models the board translating parallel to
/// the sensor: a centred line kernel, so the ground truth is the pose at mid-exposure. Noise comes
/// from a generator seeded per call, so a frame and its seed reproduce exactly.
/// Buffers are kept between calls; not thread-safe (one per thread).
class SensorModel {
 public:
  SensorModel();
  ~SensorModel();
  SensorModel(const SensorModel&) = delete;
  SensorModel& operator=(const SensorModel&) = delete;

  /// Applies `effects` in place to `gray` (width x height, rows strideBytes apart, borrowed for
  /// the call). Returns 0, or -EINVAL for bad arguments or effects that fail validate().
  int apply(const SensorEffects& effects, uint64_t seed, uint8_t* gray, int width, int height,
            int strideBytes);

  /// What apply() would give on average: `mean` (width x height floats, rows packed) gets each
  /// pixel's grey level before noise and 8-bit rounding, and `variance` (the same, doubles; may be
  /// null) the variance of apply()'s output around it: shot and read noise plus 1/12 of a level
  /// squared for the rounding. `gray` is read, not changed. For the test bed's Cramer-Rao bound.
  /// Returns 0, or -EINVAL as apply() does.
  int expected(const SensorEffects& effects, const uint8_t* gray, int width, int height,
               int strideBytes, float* mean, double* variance);

 private:
  // Defocus and motion blur of `gray` into Impl::level (0..1).
  void blur(const SensorEffects& effects, const uint8_t* gray, int width, int height,
            int strideBytes);

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace edgetrack
