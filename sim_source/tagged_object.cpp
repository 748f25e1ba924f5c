// SPDX-License-Identifier: Apache-2.0
// Tagged objects (common/tag_layout.h) as renderer targets: free-standing tags and tagged cubes.
#include "sim_source/tagged_object.h"

#include <array>
#include <cerrno>
#include <cmath>

#include <fmt/format.h>

#include "sim_source/tag_pattern.h"

namespace edgetrack {
namespace {

// The face `tag` is printed on, or -1 if it is not centred on one with its z axis into the cube.
int faceOf(const BundleTag& tag, double edgeM) {
  const Eigen::Vector3d into = tag.tagToObject.orientation.normalized() * Eigen::Vector3d::UnitZ();
  const double tolerance = 1e-6 * edgeM + 1e-9;
  for (int f = 0; f < 6; ++f) {
    const Eigen::Vector3d normal = cubeFaceNormal(f);
    if (into.dot(-normal) < 1 - 1e-9) continue;
    if ((tag.tagToObject.positionM - normal * (0.5 * edgeM)).norm() > tolerance) return -1;
    return f;
  }
  return -1;
}

Pose compose(const Pose& outer, const Pose& inner) {
  Pose p;
  p.orientation = (outer.orientation * inner.orientation).normalized();
  p.positionM = outer.orientation * inner.positionM + outer.positionM;
  return p;
}

}  // namespace

std::string taggedObjectProblem(const TagLayout& layout) {
  if (std::string e = validateLayout(layout); !e.empty()) return e;
  const TagFamilyGeometry* g = tagFamilyGeometry(layout.family);
  if (g == nullptr) return "unknown tag family";
  std::array<int, 6> used{-1, -1, -1, -1, -1, -1};
  for (std::size_t i = 0; i < layout.tags.size(); ++i) {
    const BundleTag& t = layout.tags[i];
    const double ink = t.sizeM * g->inkCells() / g->borderCells;
    if (layout.cubeEdgeM <= 0) {
      AprilTagPattern p;
      p.family = layout.family;
      p.tagId = t.tagId;
      p.sizeM = t.sizeM;
      p.paperM = t.paperM;
      if (const char* problem = aprilTagProblem(p)) {
        return fmt::format("tag[{}] (id {}): {} ({} m of ink on {} m of paper)", i, t.tagId,
                           problem, ink, t.paperM);
      }
      continue;
    }
    const int f = faceOf(t, layout.cubeEdgeM);
    if (f < 0) {
      return fmt::format(
          "tag[{}] (id {}): not centred on a face of the {} m cube (the faces are at +-{} m on "
          "the object's axes, each tag's z axis pointing into the cube)",
          i, t.tagId, layout.cubeEdgeM, layout.cubeEdgeM / 2);
    }
    if (used[static_cast<std::size_t>(f)] >= 0) {
      return fmt::format("tag[{}] (id {}) is on the same cube face as tag[{}]", i, t.tagId,
                         used[static_cast<std::size_t>(f)]);
    }
    used[static_cast<std::size_t>(f)] = static_cast<int>(i);
    if (ink > layout.cubeEdgeM * (1 + 1e-9)) {
      return fmt::format("tag[{}] (id {}): its ink ({} m) does not fit on the {} m cube face", i,
                         t.tagId, ink, layout.cubeEdgeM);
    }
  }
  return {};
}

uint32_t taggedObjectTargetCount(const TagLayout& layout) {
  return layout.cubeEdgeM > 0 ? 6u : static_cast<uint32_t>(layout.tags.size());
}

int appendTaggedObject(Scene& scene, uint16_t targetId, const TagLayout& layout,
                       const Pose& objectToCamera) {
  const uint32_t needed = taggedObjectTargetCount(layout);
  if (scene.count + needed > kMaxSceneTargets) return -ENOSPC;
  if (layout.cubeEdgeM <= 0) {
    for (const BundleTag& t : layout.tags) {
      SceneTarget& s = scene.targets[scene.count++];
      s = SceneTarget{};
      s.id = targetId;
      s.kind = PatternKind::kAprilTag;
      s.tag.family = layout.family;
      s.tag.tagId = t.tagId;
      s.tag.sizeM = t.sizeM;
      s.tag.paperM = t.paperM;
      s.pose = compose(objectToCamera, t.tagToObject);
    }
    return 0;
  }
  // Which tag is on which face; a face without one stays blank.
  std::array<const BundleTag*, 6> onFace{};
  for (const BundleTag& t : layout.tags) {
    const int f = faceOf(t, layout.cubeEdgeM);
    if (f < 0 || onFace[static_cast<std::size_t>(f)] != nullptr) return -EINVAL;
    onFace[static_cast<std::size_t>(f)] = &t;
  }
  for (std::size_t f = 0; f < 6; ++f) {
    SceneTarget& s = scene.targets[scene.count + f];
    s = SceneTarget{};
    s.id = targetId;
    s.kind = PatternKind::kAprilTag;
    s.solid = static_cast<uint32_t>(targetId) + 1;
    s.tag.family = layout.family;
    s.tag.paperM = layout.cubeEdgeM;
    if (const BundleTag* t = onFace[f]) {
      s.tag.tagId = t->tagId;
      s.tag.sizeM = t->sizeM;
      s.pose = compose(objectToCamera, t->tagToObject);
    } else {
      const Pose blank = cubeFacePose(static_cast<int>(f), layout.cubeEdgeM);
      s.tag.tagId = -1;
      s.tag.sizeM = layout.cubeEdgeM;  // blank: only the paper is drawn
      s.pose = compose(objectToCamera, blank);
    }
  }
  scene.count += 6;
  return 0;
}

}  // namespace edgetrack
