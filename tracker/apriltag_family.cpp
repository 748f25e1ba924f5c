// SPDX-License-Identifier: Apache-2.0
// libapriltag's tag families behind RAII, and their bit layout in the tag frame of tag_layout.h.
#include "tracker/apriltag_family.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

namespace edgetrack {

std::unique_ptr<TagFamilyHandle> TagFamilyHandle::create(TagFamily family) {
  apriltag_family_t* (*make)() = nullptr;
  void (*destroy)(apriltag_family_t*) = nullptr;
  switch (family) {
    case TagFamily::kTag36h11:
      make = tag36h11_create;
      destroy = tag36h11_destroy;
      break;
    case TagFamily::kTagStandard41h12:
      make = tagStandard41h12_create;
      destroy = tagStandard41h12_destroy;
      break;
    case TagFamily::kTag25h9:
      make = tag25h9_create;
      destroy = tag25h9_destroy;
      break;
    case TagFamily::kTag16h5:
      make = tag16h5_create;
      destroy = tag16h5_destroy;
      break;
  }
  if (make == nullptr) return nullptr;
  apriltag_family_t* f = make();
  if (f == nullptr) return nullptr;
  return std::unique_ptr<TagFamilyHandle>(new TagFamilyHandle(family, f, destroy));
}

TagFamilyHandle::TagFamilyHandle(TagFamily kind, apriltag_family* family,
                                 void (*destroy)(apriltag_family*))
    : kind_(kind), family_(family), destroy_(destroy) {}

TagFamilyHandle::~TagFamilyHandle() { destroy_(family_); }

int TagFamilyHandle::idCount() const { return static_cast<int>(family_->ncodes); }
int TagFamilyHandle::widthAtBorder() const { return family_->width_at_border; }
int TagFamilyHandle::totalWidth() const { return family_->total_width; }
bool TagFamilyHandle::reversedBorder() const { return family_->reversed_border; }

bool TagFamilyHandle::cellWhite(int id, int cx, int cy) const {
  // The layout of libapriltag's apriltag_to_image(): a white ring, a black ring (or, reversed,
  // a black ring around a white one), data bits at (bit_x, bit_y) from the square's corner.
  const int wab = family_->width_at_border;
  const int tw = family_->total_width;
  const int start = (tw - wab) / 2;  // the square's first cell in the pattern
  const int px = cx + start;
  const int py = cy + start;
  if (px < 0 || py < 0 || px >= tw || py >= tw) return true;  // paper
  const uint64_t code = family_->codes[id];
  for (uint32_t i = 0; i < family_->nbits; ++i) {
    if (static_cast<int32_t>(family_->bit_x[i]) == cx &&
        static_cast<int32_t>(family_->bit_y[i]) == cy) {
      return ((code >> (family_->nbits - i - 1)) & 1u) != 0;
    }
  }
  const int whiteWidth = wab + (family_->reversed_border ? 0 : 2);
  const int whiteStart = (tw - whiteWidth) / 2;
  // On the white ring: one cell wide, whiteWidth across.
  const int wx = px - whiteStart;
  const int wy = py - whiteStart;
  if (wx >= 0 && wy >= 0 && wx < whiteWidth && wy < whiteWidth &&
      (wx == 0 || wy == 0 || wx == whiteWidth - 1 || wy == whiteWidth - 1)) {
    return true;
  }
  return false;
}

}  // namespace edgetrack
