# SPDX-License-Identifier: Apache-2.0
# Checkerboard detection and PnP: gray frames in, target poses out.
add_library(edgetrack_tracker STATIC camera_file.cpp board.cpp target_tracker.cpp grid_refiner.cpp pose_solver.cpp distortion.cpp
                                     checkerboard_tracker.cpp tracker.cpp)
target_include_directories(edgetrack_tracker PUBLIC ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(edgetrack_tracker PUBLIC ${OpenCV_LIBS} edgetrack_capture edgetrack_common)
