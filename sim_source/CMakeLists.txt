# SPDX-License-Identifier: Apache-2.0
# The synthetic camera: an EGL/GLES ray-casting renderer, target trajectories and a FrameSource.
# Debian's libapriltag ships a pkg-config file; its headers live in <apriltag/...>.
if(NOT TARGET PkgConfig::APRILTAG)
  pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
endif()
add_library(edgetrack_sim STATIC renderer.cpp tag_pattern.cpp tagged_object.cpp trajectory.cpp
                                 sim_source.cpp sensor_model.cpp)
target_include_directories(edgetrack_sim PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(edgetrack_sim PUBLIC edgetrack_capture edgetrack_common
                                     PRIVATE PkgConfig::EGL PkgConfig::GLES PkgConfig::APRILTAG
                                             ${OpenCV_LIBS} fmt::fmt)
