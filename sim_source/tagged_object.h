// SPDX-License-Identifier: Apache-2.0
// Tagged objects (common/tag_layout.h) as renderer targets: free-standing tags and tagged cubes.
#pragma once

#include <cstdint>
#include <string>

#include "common/pose.h"
#include "common/tag_layout.h"
#include "sim_source/renderer.h"

namespace edgetrack {

/// Empty if appendTaggedObject() can draw `layout`, else why not: validateLayout()'s checks;
/// every tag's paper covering its ink (see AprilTagPattern::paperM); for a cube
/// (cubeEdgeM > 0), every tag centred on a different face of the cube (the cube's faces are
/// normal to the object frame's axes, at +-cubeEdgeM/2), its z axis into the cube and its ink
/// inside the face. Allocates; call it when configuring, not per frame.
std::string taggedObjectProblem(const TagLayout& layout);

/// How many Scene targets appendTaggedObject() adds for `layout`: one per tag, or 6 for a cube.
uint32_t taggedObjectTargetCount(const TagLayout& layout);

/// Appends to `scene` the planar targets that draw `layout` with its object frame at
/// `objectToCamera` (object frame -> camera frame), every one with SceneTarget::id `targetId`:
///  - free-standing tags (cubeEdgeM == 0): one kAprilTag target per BundleTag, on a sheet of
///    its paperM at objectToCamera * tagToObject; a sheet seen from behind shows
///    Material::backAlbedo, and sheets occlude each other by depth;
///  - a cube: its six faces as one solid (SceneTarget::solid = targetId + 1), each face a white
///    square of cubeEdgeM with its tag printed at the centre (a face without a tag is left
///    blank); the faces turned away from the camera are hidden, so the cube occludes itself as
///    a solid does.
/// Allocation-free (SimSource calls it every frame). Returns 0; -ENOSPC if the scene lacks room
/// (nothing is added); -EINVAL if a cube's tag does not sit on a face (taggedObjectProblem()
/// says which).
int appendTaggedObject(Scene& scene, uint16_t targetId, const TagLayout& layout,
                       const Pose& objectToCamera);

}  // namespace edgetrack
