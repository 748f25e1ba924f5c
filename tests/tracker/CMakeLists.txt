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
edgetrack_add_test(tracker_checkerboard_detector_test SOURCES checkerboard_detector_test.cpp
                   LIBS edgetrack_tracker_test_support LABEL tracker)
edgetrack_add_test(tracker_tracker_test SOURCES tracker_test.cpp LIBS edgetrack_tracker_test_support
                   LABEL tracker)
edgetrack_add_test(tracker_board_locator_test SOURCES board_locator_test.cpp
                   LIBS edgetrack_tracker_test_support LABEL tracker)
edgetrack_add_test(tracker_grid_refiner_test SOURCES grid_refiner_test.cpp
                   LIBS edgetrack_tracker edgetrack_sim LABEL tracker)
edgetrack_add_test(tracker_distortion_test SOURCES distortion_test.cpp LIBS edgetrack_tracker
                   LABEL tracker)
edgetrack_add_test(tracker_apriltag_table_test SOURCES apriltag_table_test.cpp
                   LIBS edgetrack_tracker LABEL tracker)
edgetrack_add_test(tracker_pose_history_test SOURCES pose_history_test.cpp LIBS edgetrack_tracker
                   LABEL tracker)
edgetrack_add_test(tracker_pose_solver_test SOURCES pose_solver_test.cpp LIBS edgetrack_tracker
                   LABEL tracker)

# AprilTags: an exact tag renderer of libapriltag's layout, the detector, tags and bundles.
add_library(edgetrack_tag_image_test_support STATIC tag_image.cpp)
target_include_directories(edgetrack_tag_image_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(edgetrack_tag_image_test_support PUBLIC edgetrack_tracker)
edgetrack_add_test(tracker_tag_image_test SOURCES tag_image_test.cpp
                   LIBS edgetrack_tag_image_test_support LABEL tracker)
edgetrack_add_test(tracker_apriltag_test SOURCES apriltag_test.cpp
                   LIBS edgetrack_tag_image_test_support LABEL tracker)
edgetrack_add_test(tracker_apriltag_rendered_test SOURCES apriltag_rendered_test.cpp
                   LIBS edgetrack_tracker edgetrack_sim LABEL tracker)
edgetrack_add_test(tracker_tag_bundle_test SOURCES tag_bundle_test.cpp
                   LIBS edgetrack_tag_image_test_support LABEL tracker)
# Interposes malloc (common/alloc_counter.h): its own binary.
add_executable(tracker_apriltag_allocation_test apriltag_allocation_test.cpp)
target_link_libraries(tracker_apriltag_allocation_test PRIVATE edgetrack_tag_image_test_support
                      edgetrack_alloc_counter GTest::gtest GTest::gtest_main)
gtest_discover_tests(tracker_apriltag_allocation_test PROPERTIES LABELS "tracker"
                     DISCOVERY_TIMEOUT 60)
edgetrack_add_test(tracker_background_search_test SOURCES background_search_test.cpp
                   LIBS edgetrack_tracker LABEL tracker)
