// SPDX-License-Identifier: Apache-2.0
// Tag families and tagged-object layouts: names, validation and the ready-made cube.
#include "common/tag_layout.h"

#include <array>
#include <cmath>
#include <set>

#include <fmt/format.h>

namespace edgetrack {
namespace {

struct FamilyInfo {
  TagFamily family;
  const char* name;
  int idCount;        // ncodes of libapriltag 3.3's family
  int widthAtBorder;  // width_at_border: cells across the black border's outer square
  int printedWidth;   // cells across the printed square: total_width, plus one white cell on
                      // each side where the family's own outer ring is data (tagStandard41h12)
};

constexpr std::array<FamilyInfo, 4> kFamilies{{
    {TagFamily::kTag36h11, "tag36h11", 587, 8, 10},
    {TagFamily::kTagStandard41h12, "tagStandard41h12", 2115, 5, 11},
    {TagFamily::kTag25h9, "tag25h9", 35, 7, 9},
    {TagFamily::kTag16h5, "tag16h5", 30, 6, 8},
}};

const FamilyInfo* info(TagFamily family) {
  for (const FamilyInfo& f : kFamilies) {
    if (f.family == family) return &f;
  }
  return nullptr;
}

}  // namespace

const char* tagFamilyName(TagFamily family) {
  const FamilyInfo* f = info(family);
  return f != nullptr ? f->name : "unknown";
}

std::optional<TagFamily> tagFamilyFromName(std::string_view name) {
  for (const FamilyInfo& f : kFamilies) {
    if (name == f.name) return f.family;
  }
  return std::nullopt;
}

int tagFamilyIdCount(TagFamily family) {
  const FamilyInfo* f = info(family);
  return f != nullptr ? f->idCount : 0;
}

double tagFamilyPrintedRatio(TagFamily family) {
  const FamilyInfo* f = info(family);
  return f != nullptr ? static_cast<double>(f->printedWidth) / f->widthAtBorder : 0.0;
}

std::string validateLayout(const TagLayout& layout) {
  if (info(layout.family) == nullptr) return "unknown tag family";
  if (layout.tags.empty()) return "a layout needs at least one tag";
  if (layout.tags.size() > static_cast<std::size_t>(kMaxLayoutTags)) {
    return fmt::format("{} tags; at most {} per layout", layout.tags.size(), kMaxLayoutTags);
  }
  if (!(layout.cubeEdgeM >= 0.0) || !std::isfinite(layout.cubeEdgeM)) {
    return "cube edge must be >= 0";
  }
  std::set<int> seen;
  const int idCount = tagFamilyIdCount(layout.family);
  for (std::size_t i = 0; i < layout.tags.size(); ++i) {
    const BundleTag& t = layout.tags[i];
    if (t.tagId < 0 || t.tagId >= idCount) {
      return fmt::format("tag[{}]: id {} is not a {} id (0..{})", i, t.tagId,
                         tagFamilyName(layout.family), idCount - 1);
    }
    if (!seen.insert(t.tagId).second)
      return fmt::format("tag[{}]: id {} appears twice", i, t.tagId);
    if (!(t.sizeM > 0.0) || !std::isfinite(t.sizeM)) {
      return fmt::format("tag[{}]: size must be > 0", i);
    }
    if (!(t.paperM >= t.sizeM) || !std::isfinite(t.paperM)) {
      return fmt::format("tag[{}]: paper ({} m) must be at least the tag size ({} m)", i, t.paperM,
                         t.sizeM);
    }
    if (!t.tagToObject.positionM.allFinite() || !t.tagToObject.orientation.coeffs().allFinite() ||
        std::abs(t.tagToObject.orientation.norm() - 1.0) > 1e-6) {
      return fmt::format("tag[{}]: pose must be finite with a unit quaternion", i);
    }
  }
  return {};
}

namespace {

// Outward normal of each face and the direction that is "down" on it as printed.
struct CubeFace {
  Eigen::Vector3d normal;
  Eigen::Vector3d down;
};

const std::array<CubeFace, 6>& cubeFaces() {
  static const std::array<CubeFace, 6> faces{{
      {{1, 0, 0}, {0, 0, -1}},
      {{-1, 0, 0}, {0, 0, -1}},
      {{0, 1, 0}, {0, 0, -1}},
      {{0, -1, 0}, {0, 0, -1}},
      {{0, 0, 1}, {-1, 0, 0}},
      {{0, 0, -1}, {1, 0, 0}},
  }};
  return faces;
}

}  // namespace

Eigen::Vector3d cubeFaceNormal(int face) {
  return cubeFaces()[static_cast<std::size_t>(face % 6)].normal;
}

Pose cubeFacePose(int face, double edgeM) {
  const CubeFace& f = cubeFaces()[static_cast<std::size_t>(face % 6)];
  Eigen::Matrix3d r;
  r.col(2) = -f.normal;  // into the printed face, i.e. into the cube
  r.col(1) = f.down;
  r.col(0) = f.down.cross(-f.normal);
  Pose pose;
  pose.orientation = Eigen::Quaterniond(r).normalized();
  pose.positionM = f.normal * (edgeM / 2.0);
  return pose;
}

TagLayout cubeLayout(const std::string& name, TagFamily family, double edgeM, double tagSizeM,
                     int firstId) {
  TagLayout layout;
  layout.name = name;
  layout.family = family;
  layout.cubeEdgeM = edgeM;
  for (int face = 0; face < 6; ++face) {
    BundleTag tag;
    tag.tagId = firstId + face;
    tag.sizeM = tagSizeM;
    tag.paperM = edgeM;
    tag.tagToObject = cubeFacePose(face, edgeM);
    layout.tags.push_back(tag);
  }
  return layout;
}

}  // namespace edgetrack
