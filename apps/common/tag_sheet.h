// SPDX-License-Identifier: Apache-2.0
// Printable sheets of AprilTags at their exact physical size, as SVG pages.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "common/tag_layout.h"

namespace edgetrack {

struct SheetOptions {
  double pageWidthMm = 210.0;  ///< A4 portrait by default
  double pageHeightMm = 297.0;
  double marginMm = 12.0;  ///< kept clear on every side (printers cannot print to the edge)
  double gapMm = 8.0;      ///< between neighbouring tags' paper squares, and for the labels
};

/// One tag on the sheet: its id, its printed size, and the caption under it.
struct SheetTag {
  int tagId = 0;
  double sizeM = 0;   ///< the family's sizing square (tag_layout.h), metres
  double paperM = 0;  ///< the white square around it, outlined as a cut line
  std::string caption;
};

/// Colour of a cell of a tag's printed pattern (true = white), cells counted from the corner of
/// the width_at_border square (so the pattern spans [-(total - wab) / 2, wab + (total - wab) / 2)
/// per axis); what TagFamilyHandle::cellWhite answers.
using CellColour = std::function<bool(int tagId, int cx, int cy)>;

/// Lays `tags` out in rows on as many pages as they need, each page one SVG document whose user
/// unit is the millimetre (width/height in mm, so printing at 100 % gives the exact size).
/// Returns an empty vector and sets *error when a tag does not fit on a page.
std::vector<std::string> tagSheetSvg(TagFamily family, int widthAtBorder, int totalWidth,
                                     const CellColour& cell, const std::vector<SheetTag>& tags,
                                     const SheetOptions& options, std::string* error);

/// The tags of a layout with captions naming the object, the tag, and which of the object's
/// axes the printed tag's top edge must face when it is stuck on.
std::vector<SheetTag> sheetTagsOf(const TagLayout& layout);

}  // namespace edgetrack
