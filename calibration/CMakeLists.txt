# SPDX-License-Identifier: Apache-2.0
# Extrinsics calibration, off the frame path: a target at a known world pose, and the joint
# least-squares over several cameras (Ceres).
find_package(Ceres REQUIRED)
add_library(edgetrack_calibration STATIC reference_extrinsics.cpp joint_extrinsics.cpp)
target_include_directories(edgetrack_calibration PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(edgetrack_calibration PUBLIC edgetrack_fusion edgetrack_tracker
                                                   edgetrack_common Eigen3::Eigen
                                            PRIVATE Ceres::ceres fmt::fmt)
