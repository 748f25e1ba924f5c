// SPDX-License-Identifier: Apache-2.0
// The printed cells of AprilTags, copied once from libapriltag's own family tables.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/tag_layout.h"

namespace edgetrack {

/// The cell grid of a family, as libapriltag's apriltag_family_t describes it. A tag is a square
/// of totalCells x totalCells cells; the square the detector's four corners lie on is the
/// centred borderCells x borderCells square (width_at_border). In the tag frame of
/// common/tag_layout.h one cell is sizeM / borderCells wide and cell (col, row) spans
/// x in [(col - totalCells/2) c, (col + 1 - totalCells/2) c], likewise y with row.
struct TagFamilyGeometry {
  int totalCells = 0;   ///< total_width
  int borderCells = 0;  ///< width_at_border
  /// reversed_border: the border square is white with black around it, and data bits lie
  /// outside it (tagStandard41h12), so ink reaches the pattern's edge.
  bool reversedBorder = false;

  /// Cells across the square that may hold black ink: the border square, or for a reversed
  /// border the whole pattern (the outermost ring of a normal family is white).
  int inkCells() const { return reversedBorder ? totalCells : borderCells; }
};

/// The grid of a supported family (constants of libapriltag 3.3; TagCodebook::create() checks
/// them against the library); nullptr for an unknown family.
const TagFamilyGeometry* tagFamilyGeometry(TagFamily family);

/// The cells of one tag. Bit (row * totalCells + col) of `black` is set where the cell is black.
struct TagCells {
  TagFamilyGeometry geometry;
  std::array<uint64_t, 2> black{};  ///< at most 128 cells: every supported family has <= 10x10

  bool isBlack(int col, int row) const {
    const int t = geometry.totalCells;
    if (col < 0 || row < 0 || col >= t || row >= t) return false;
    const int n = row * t + col;
    return ((black[static_cast<std::size_t>(n >> 6)] >> (n & 63)) & 1u) != 0;
  }
  int blackCount() const;
};

/// The four families' codes and bit positions, read from libapriltag (tag36h11_create() etc.)
/// and freed at once, so that looking up a tag later needs neither libapriltag nor allocation.
class TagCodebook {
 public:
  /// Returns nullptr and sets *error if libapriltag's families differ from tagFamilyGeometry()
  /// or do not fit TagCells.
  static std::unique_ptr<TagCodebook> create(std::string* error);

  /// Fills *out with tag `tagId` of `family` laid out as libapriltag's apriltag_to_image()
  /// draws it: black everywhere but the white ring around the border square and the set bits.
  /// Returns 0, or -EINVAL for an unknown family or an id outside 0..count-1. Allocation-free.
  int cells(TagFamily family, int tagId, TagCells* out) const;

 private:
  struct Family {
    TagFamily family{};
    TagFamilyGeometry geometry;
    std::vector<uint64_t> codes;
    std::vector<int> bitX;  ///< relative to the border square's first cell; may be negative
    std::vector<int> bitY;
  };
  TagCodebook() = default;
  const Family* find(TagFamily family) const;
  std::vector<Family> families_;
};

}  // namespace edgetrack
