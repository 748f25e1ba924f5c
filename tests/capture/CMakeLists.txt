# SPDX-License-Identifier: Apache-2.0
edgetrack_add_test(capture_memory_source_test SOURCES memory_source_test.cpp
                   LIBS edgetrack_capture LABEL capture)
edgetrack_add_test(capture_frame_source_test SOURCES frame_source_test.cpp
                   LIBS edgetrack_capture LABEL capture)
edgetrack_add_test(capture_v4l2_device_test SOURCES v4l2_device_test.cpp
                   LIBS edgetrack_v4l2 LABEL capture)
edgetrack_add_test(capture_v4l2_source_test SOURCES v4l2_source_test.cpp
                   LIBS edgetrack_v4l2 LABEL capture)
edgetrack_add_test(capture_mjpeg_decoder_test SOURCES mjpeg_decoder_test.cpp
                   LIBS edgetrack_v4l2 LABEL capture)
edgetrack_add_test(capture_libcamera_source_test SOURCES libcamera_source_test.cpp
                   LIBS edgetrack_libcamera LABEL capture)

# The tests against the kernel's vivid driver run inside a qemu VM (tests/vm): the host kernel has
# no V4L2. The program is built here and is not run by ctest directly.
add_executable(capture_v4l2_vivid_test v4l2_vivid_test.cpp
                                       ${PROJECT_SOURCE_DIR}/tests/transport/allocation_counter.cpp)
target_link_libraries(capture_v4l2_vivid_test PRIVATE edgetrack_v4l2 GTest::gtest
                                                      GTest::gtest_main)
add_test(NAME vm_v4l2_vivid_test
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/vm/run_vm_tests.sh
                 $<TARGET_FILE:capture_v4l2_vivid_test>)
set_tests_properties(vm_v4l2_vivid_test PROPERTIES
                     ENVIRONMENT "VM_WORK=${CMAKE_BINARY_DIR}/vm"
                     LABELS "capture;vm" TIMEOUT 600
                     # vivid drops frames when the emulated CPU falls behind; alone, it does not.
                     RUN_SERIAL TRUE)

# `edgetrack list-cameras` on a machine without cameras (the host here): says so, exits 0.
add_test(NAME capture_list_cameras_none COMMAND $<TARGET_FILE:edgetrack> list-cameras)
set_tests_properties(capture_list_cameras_none PROPERTIES
                     PASS_REGULAR_EXPRESSION "V4L2: no video devices.*libcamera: no cameras"
                     LABELS capture)
