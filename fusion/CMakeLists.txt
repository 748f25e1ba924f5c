# SPDX-License-Identifier: Apache-2.0
# World frame and fusion: extrinsics, edge-host clock sync, and the per-target pose filter.
add_library(edgetrack_fusion STATIC extrinsics.cpp clock_sync.cpp pose_filter.cpp)
target_include_directories(edgetrack_fusion PUBLIC ${PROJECT_SOURCE_DIR})
# OpenCV only for FileStorage, the YAML reader the camera files already use, behind the same
# guards (common/file_storage.h).
target_link_libraries(edgetrack_fusion PUBLIC edgetrack_common Eigen3::Eigen
                                       PRIVATE edgetrack_file_storage fmt::fmt)
