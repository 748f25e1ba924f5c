# SPDX-License-Identifier: Apache-2.0
# Checkerboard and AprilTag detection and PnP: gray frames in, target poses out.
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
add_library(edgetrack_tracker STATIC camera_file.cpp board.cpp target_tracker.cpp grid_refiner.cpp edge_profile.cpp board_locator.cpp pose_solver.cpp distortion.cpp
                                     checkerboard_detector.cpp checkerboard_tracker.cpp tracker.cpp apriltag_family.cpp
                                     apriltag_detector.cpp apriltag_refine.cpp apriltag_pose.cpp
                                     apriltag_tracker.cpp tag_bundle_tracker.cpp
                                     tag_target.cpp background_search.cpp apriltag_table.cpp pose_history.cpp)
target_include_directories(edgetrack_tracker PUBLIC ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(edgetrack_tracker PUBLIC ${OpenCV_LIBS} PkgConfig::APRILTAG edgetrack_capture edgetrack_common
                      PRIVATE edgetrack_file_storage)
# The detector's per-pixel loops (blur, saddle response, maxima) vectorise at -O3; GCC 12's -O2
# cost model leaves them scalar, at twice the cost of a full search (docs/BENCHMARKS.md).
set_source_files_properties(checkerboard_detector.cpp PROPERTIES COMPILE_OPTIONS -O3)
