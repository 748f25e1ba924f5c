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
edgetrack_add_test(capture_supervised_source_test SOURCES supervised_source_test.cpp
                   LIBS edgetrack_pipeline LABEL capture)

# The tests against the kernel's vivid driver run inside a qemu VM (tests/vm): the host kernel has
# no V4L2. The program is built here and is not run by ctest directly.
add_executable(capture_v4l2_vivid_test v4l2_vivid_test.cpp
                                       $<TARGET_OBJECTS:edgetrack_alloc_counter>)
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

# End to end through the driver, in the VM (tests/vm): frames rendered here by the synthetic
# camera go out of vivid's HDMI output, loop into its HDMI input and are captured and posed
# (capture_v4l2_loop_test); then edgetrackd itself runs on that input while faults are injected
# and a subscriber in the VM checks the status and pose channels (capture_daemon_vivid_test).
add_library(edgetrack_vivid_loop STATIC loop_scene.cpp vivid_loop.cpp)
target_include_directories(edgetrack_vivid_loop PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(edgetrack_vivid_loop PUBLIC edgetrack_v4l2 edgetrack_common fmt::fmt)
add_executable(capture_loop_frames loop_frames_tool.cpp)
target_link_libraries(capture_loop_frames PRIVATE edgetrack_vivid_loop edgetrack_app)
add_executable(capture_v4l2_loop_test v4l2_loop_test.cpp)
target_link_libraries(capture_v4l2_loop_test PRIVATE edgetrack_vivid_loop edgetrack_app
                                                     GTest::gtest)
add_executable(capture_daemon_vivid_test daemon_vivid_test.cpp)
target_link_libraries(capture_daemon_vivid_test PRIVATE edgetrack_vivid_loop edgetrack_transport
                                                        GTest::gtest GTest::gtest_main)

# The scene, rendered on the host (the VM has no EGL), with the poses of its frames fed directly.
add_test(NAME vm_loop_scene COMMAND capture_loop_frames ${CMAKE_BINARY_DIR}/vm-loop-scene 8)
set_tests_properties(vm_loop_scene PROPERTIES FIXTURES_SETUP vm_loop_scene LABELS "capture;vm")
# One boot for both programs: LCM multicast on the VM's own loopback (the VM has no other
# network), the scene in /data.
add_test(NAME vm_v4l2_end_to_end_test
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/vm/run_vm_tests.sh --name e2e
                 --file ${CMAKE_BINARY_DIR}/vm-loop-scene:/data --bin $<TARGET_FILE:edgetrackd>
                 --bin $<TARGET_FILE:capture_daemon_vivid_test>
                 --setup "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo"
                 $<TARGET_FILE:capture_v4l2_loop_test> --then capture_daemon_vivid_test)
set_tests_properties(vm_v4l2_end_to_end_test PROPERTIES
                     ENVIRONMENT "VM_WORK=${CMAKE_BINARY_DIR}/vm"
                     FIXTURES_REQUIRED vm_loop_scene
                     LABELS "capture;vm" TIMEOUT 600 RUN_SERIAL TRUE)
