// SPDX-License-Identifier: Apache-2.0
// AprilTag families, the tag frame, and tagged objects (rigid sets of tags): shared by the
// renderer, the tracker and the configuration.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/pose.h"

namespace edgetrack {

/// The tag families edgetrack supports, all from Debian's libapriltag 3.3.
enum class TagFamily : uint8_t {
  kTag36h11 = 1,          ///< the default: 587 ids, minimum Hamming distance 11
  kTagStandard41h12 = 2,  ///< 2115 ids; its data bits extend outside the black border
  kTag25h9 = 3,           ///< 35 ids
  kTag16h5 = 4,           ///< 30 ids, Hamming distance 5: produces ghost detections in clutter
};

/// "tag36h11", "tagStandard41h12", "tag25h9", "tag16h5".
const char* tagFamilyName(TagFamily family);
/// The inverse of tagFamilyName; nullopt for anything else.
std::optional<TagFamily> tagFamilyFromName(std::string_view name);
/// Number of ids in the family (ids are 0 .. count-1).
int tagFamilyIdCount(TagFamily family);
/// The edge of the family's printed square with a white quiet zone of one cell, over its tag
/// size: libapriltag's total_width / width_at_border where its outer ring is already white (1.25
/// for tag36h11), (total_width + 2) / width_at_border for tagStandard41h12, whose outer ring is
/// data. A tag printed with less white around it than this is not reliably detected.
double tagFamilyPrintedRatio(TagFamily family);

/// The tag frame, used by every module: origin at the centre of the tag's black border square;
/// x along increasing bit columns and y along increasing bit rows of the tag as libapriltag lays
/// it out (so a tag printed upright and facing the camera has x right and y down, like a
/// checkerboard); z = x cross y points into the printed face, which is the z = 0 plane seen from
/// -z. `sizeM` is libapriltag's "tag size": the edge of the square of width_at_border cells whose
/// corners it reports (the black border's outer edge for tag36h11, tag25h9 and tag16h5; for
/// tagStandard41h12, whose border is reversed, the edge between its black ring and the white one
/// inside it). Those corners sit at (+-sizeM/2, +-sizeM/2, 0).
///
/// One tag of a tagged object: where the tag frame sits in the object frame.
struct BundleTag {
  int tagId = 0;
  double sizeM = 0.0;
  /// The white square the tag is printed on, centred on the tag, metres (rendering and printed
  /// sheets only). For a cube this is the face.
  double paperM = 0.0;
  Pose tagToObject;  ///< p_object = tagToObject * p_tag
};

/// A tagged object: a rigid set of tags of one family with known poses in the object's frame.
struct TagLayout {
  std::string name;
  TagFamily family = TagFamily::kTag36h11;
  std::vector<BundleTag> tags;
  /// > 0: the tags are printed on the faces of a solid cube of this edge centred on the object
  /// origin (the renderer draws its body so faces occlude each other); 0: free-standing tags.
  double cubeEdgeM = 0.0;
};

/// Empty if `layout` is usable (a family, 1..kMaxLayoutTags tags, distinct ids valid for the
/// family, sizes > 0, paper >= size, unit quaternions), else what is wrong, naming the tag.
std::string validateLayout(const TagLayout& layout);

/// Most tags in one layout (and in one observation's list of tag ids).
inline constexpr int kMaxLayoutTags = 64;

/// Faces of a cube as cubeLayout numbers them: 0..5 are +x, -x, +y, -y, +z, -z.
/// The outward normal of face `face` (object frame, unit length).
Eigen::Vector3d cubeFaceNormal(int face);
/// The tag frame of face `face` of a cube of edge `edgeM` centred on the object origin: at the
/// face's centre, z into the cube, printed upright (as cubeLayout places its tags).
Pose cubeFacePose(int face, double edgeM);

/// A cube of `edgeM` centred on the object origin with one tag of `tagSizeM` on each face, ids
/// firstId .. firstId+5 on the faces +x, -x, +y, -y, +z, -z (each tag's z axis points into the
/// cube; its x and y follow the right-hand rule so the sheet prints every face upright).
TagLayout cubeLayout(const std::string& name, TagFamily family, double edgeM, double tagSizeM,
                     int firstId);

}  // namespace edgetrack
