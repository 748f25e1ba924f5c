// SPDX-License-Identifier: Apache-2.0
// Test helper: libapriltag's detector run directly on a rendered gray image, corners in OpenCV's
// pixel convention.
#pragma once

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "common/tag_layout.h"

namespace edgetrack::testing {

struct Detection {
  int id = -1;
  int hamming = 0;
  double decisionMargin = 0;
  /// libapriltag's p[0..3] minus 0.5 px: pixel centres at integers, like OpenCV.
  std::array<Eigen::Vector2d, 4> corners;
};

/// Detects tags of `family` in a gray image (width x height, rows `stride` bytes apart) at full
/// resolution with edge refinement, as the tracker's most exact setting would.
inline std::vector<Detection> detectTags(const uint8_t* pixels, int width, int height, int stride,
                                         TagFamily family) {
  apriltag_family_t* (*create)() = tag36h11_create;
  void (*destroy)(apriltag_family_t*) = tag36h11_destroy;
  switch (family) {
    case TagFamily::kTag36h11:
      break;
    case TagFamily::kTagStandard41h12:
      create = tagStandard41h12_create;
      destroy = tagStandard41h12_destroy;
      break;
    case TagFamily::kTag25h9:
      create = tag25h9_create;
      destroy = tag25h9_destroy;
      break;
    case TagFamily::kTag16h5:
      create = tag16h5_create;
      destroy = tag16h5_destroy;
      break;
  }
  std::unique_ptr<apriltag_family_t, void (*)(apriltag_family_t*)> fam(create(), destroy);
  std::unique_ptr<apriltag_detector_t, void (*)(apriltag_detector_t*)> det(
      apriltag_detector_create(), apriltag_detector_destroy);
  apriltag_detector_add_family_bits(det.get(), fam.get(), 2);
  det->quad_decimate = 1.0f;
  det->quad_sigma = 0.0f;
  det->nthreads = 1;
  det->refine_edges = true;
  image_u8_t image{width, height, stride, const_cast<uint8_t*>(pixels)};
  std::unique_ptr<zarray_t, void (*)(zarray_t*)> found(apriltag_detector_detect(det.get(), &image),
                                                       apriltag_detections_destroy);
  std::vector<Detection> out;
  for (int i = 0; found != nullptr && i < zarray_size(found.get()); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(found.get(), i, &d);
    Detection r;
    r.id = d->id;
    r.hamming = d->hamming;
    r.decisionMargin = d->decision_margin;
    for (int k = 0; k < 4; ++k) r.corners[k] = Eigen::Vector2d(d->p[k][0] - 0.5, d->p[k][1] - 0.5);
    out.push_back(r);
  }
  // The detector is destroyed before its family (it holds a pointer to it).
  found.reset();
  det.reset();
  return out;
}

/// The tag-frame corner that libapriltag's p[k] lies on, as renderer.h documents it.
inline Eigen::Vector3d tagCornerOfDetectionIndex(int k, double sizeM) {
  const double h = sizeM / 2;
  static constexpr std::array<std::array<double, 2>, 4> kSigns{
      {{-1, 1}, {1, 1}, {1, -1}, {-1, -1}}};
  return {kSigns[k][0] * h, kSigns[k][1] * h, 0.0};
}

}  // namespace edgetrack::testing
