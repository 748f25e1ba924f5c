# SPDX-License-Identifier: Apache-2.0
# Tests of the extrinsics calibration, on views rendered by the synthetic camera's renderer.
add_library(edgetrack_calibration_test_support STATIC board_views.cpp)
target_include_directories(edgetrack_calibration_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(edgetrack_calibration_test_support PUBLIC edgetrack_sim edgetrack_tracker)
edgetrack_add_test(calibration_reference_extrinsics_test SOURCES reference_extrinsics_test.cpp
                   LIBS edgetrack_calibration edgetrack_calibration_test_support LABEL calibration)
edgetrack_add_test(calibration_joint_extrinsics_test SOURCES joint_extrinsics_test.cpp
                   LIBS edgetrack_calibration edgetrack_calibration_test_support LABEL calibration)
# The command itself, on images written to disk.
edgetrack_add_test(calibration_extrinsics_cli_test SOURCES extrinsics_cli_test.cpp
                   LIBS edgetrack_calibration edgetrack_calibration_test_support LABEL calibration)
target_compile_definitions(calibration_extrinsics_cli_test
                           PRIVATE EDGETRACK_BINARY="$<TARGET_FILE:edgetrack>")
add_dependencies(calibration_extrinsics_cli_test edgetrack)
