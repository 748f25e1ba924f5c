// SPDX-License-Identifier: Apache-2.0
// libapriltag's tag families behind RAII, and their bit layout in the tag frame of tag_layout.h.
#pragma once

#include <cstdint>
#include <memory>

#include "common/tag_layout.h"

struct apriltag_family;

namespace edgetrack {

/// Owns one libapriltag family (created by its tagXXX_create, freed by its tagXXX_destroy).
class TagFamilyHandle {
 public:
  /// nullptr for a family libapriltag does not provide.
  static std::unique_ptr<TagFamilyHandle> create(TagFamily family);
  ~TagFamilyHandle();
  TagFamilyHandle(const TagFamilyHandle&) = delete;
  TagFamilyHandle& operator=(const TagFamilyHandle&) = delete;

  /// Borrowed; valid while this handle lives. libapriltag wants a non-const pointer.
  apriltag_family* get() const { return family_; }
  TagFamily family() const { return kind_; }

  int idCount() const;
  /// Cells across the square whose corners libapriltag reports ("width_at_border"): the tag's
  /// sizeM spans this many cells. For tagStandard41h12 (reversed border) that square is the
  /// inner edge of the black ring, as libapriltag's own pose code measures it.
  int widthAtBorder() const;
  /// Cells across the whole printed pattern, white border included ("total_width").
  int totalWidth() const;
  /// true: the square is white inside and black outside (tagStandard41h12).
  bool reversedBorder() const;
  /// Colour (true = white) of cell (cx, cy) of the printed pattern of `id`, counted in cells
  /// from the corner of the square of widthAtBorder() (so the square is 0..wab-1; the pattern
  /// reaches out to the total width; outside it is white paper).
  bool cellWhite(int id, int cx, int cy) const;

 private:
  TagFamilyHandle(TagFamily kind, apriltag_family* family, void (*destroy)(apriltag_family*));

  TagFamily kind_;
  apriltag_family* family_;
  void (*destroy_)(apriltag_family*);
};

}  // namespace edgetrack
