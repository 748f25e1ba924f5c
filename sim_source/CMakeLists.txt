# SPDX-License-Identifier: Apache-2.0
# The synthetic camera: an EGL/GLES ray-casting renderer, target trajectories and a FrameSource.
add_library(edgetrack_sim STATIC renderer.cpp trajectory.cpp sim_source.cpp sensor_model.cpp)
target_include_directories(edgetrack_sim PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(edgetrack_sim PUBLIC edgetrack_capture edgetrack_common
                                     PRIVATE PkgConfig::EGL PkgConfig::GLES ${OpenCV_LIBS} fmt::fmt)
