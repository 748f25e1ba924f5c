# SPDX-License-Identifier: Apache-2.0
# The test-only board renderer, shared by the tracker tests.
add_library(edgetrack_tracker_test_support STATIC board_image.cpp)
target_include_directories(edgetrack_tracker_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(edgetrack_tracker_test_support PUBLIC edgetrack_tracker edgetrack_sim)

edgetrack_add_test(tracker_board_image_test SOURCES board_image_test.cpp
                   LIBS edgetrack_tracker_test_support LABEL tracker)
edgetrack_add_test(tracker_camera_file_test SOURCES camera_file_test.cpp LIBS edgetrack_tracker
                   LABEL tracker)
edgetrack_add_test(tracker_board_test SOURCES board_test.cpp LIBS edgetrack_tracker LABEL tracker)
edgetrack_add_test(tracker_checkerboard_tracker_test SOURCES checkerboard_tracker_test.cpp
                   LIBS edgetrack_tracker_test_support LABEL tracker)
edgetrack_add_test(tracker_tracker_test SOURCES tracker_test.cpp LIBS edgetrack_tracker_test_support
                   LABEL tracker)
edgetrack_add_test(tracker_grid_refiner_test SOURCES grid_refiner_test.cpp
                   LIBS edgetrack_tracker edgetrack_sim LABEL tracker)
edgetrack_add_test(tracker_distortion_test SOURCES distortion_test.cpp LIBS edgetrack_tracker
                   LABEL tracker)
edgetrack_add_test(tracker_pose_solver_test SOURCES pose_solver_test.cpp LIBS edgetrack_tracker
                   LABEL tracker)
