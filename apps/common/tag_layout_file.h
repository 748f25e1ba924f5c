// SPDX-License-Identifier: Apache-2.0
// Tagged-object layout files (TOML): which tags an object carries and where.
#pragma once

#include <optional>
#include <string>

#include "common/tag_layout.h"

namespace edgetrack {

/// Reads a layout file. Either a cube in one table:
///
///   name = "cube50"
///   family = "tag36h11"
///   [cube]
///   edge_m = 0.05        # the cube's edge
///   tag_size_m = 0.04    # each face's tag (black border's outer edge)
///   first_id = 0         # ids first_id .. first_id+5 on faces +x, -x, +y, -y, +z, -z
///
/// or any rigid set of tags, one [[tag]] each (a plate, a tool, a box):
///
///   [[tag]]
///   id = 3
///   size_m = 0.03
///   paper_m = 0.0375                 # optional: the white square around it (default: the
///                                    # family's own border, size * total/border width)
///   position_m = [0.05, 0.0, 0.0]    # the tag's centre in the object frame
///   rotation_wxyz = [1, 0, 0, 0]     # tag frame -> object frame; or instead:
///   # rotation_rpy_deg = [r, p, y]   # R = Rz(y) Ry(p) Rx(r), fixed axes
///
/// (cube_edge_m = E at the top level draws the [[tag]]s on a solid cube of edge E.)
/// Returns nullopt and sets *error to "FILE:LINE: key: why" on failure; the result passed
/// validateLayout().
std::optional<TagLayout> loadTagLayout(const std::string& path, std::string* error);
/// The same from text; `name` stands in for the file name in messages.
std::optional<TagLayout> parseTagLayout(const std::string& text, const std::string& name,
                                        std::string* error);
/// A layout as a file loadTagLayout reads back to the same tags (every tag written out).
std::string formatTagLayout(const TagLayout& layout);

}  // namespace edgetrack
