# SPDX-License-Identifier: Apache-2.0
# The test bed: its library, and reduced presets that fail when accuracy falls below the targets.
edgetrack_add_test(testbed_preset_test SOURCES preset_test.cpp LIBS edgetrack_testbed
                   LABEL testbed)
target_compile_definitions(testbed_preset_test
                           PRIVATE EDGETRACK_PRESETS_DIR="${PROJECT_SOURCE_DIR}/presets")
edgetrack_add_test(testbed_sweep_report_test SOURCES sweep_report_test.cpp LIBS edgetrack_testbed
                   LABEL testbed)
edgetrack_add_test(testbed_hard_sample_test SOURCES hard_sample_test.cpp LIBS edgetrack_testbed
                   LABEL testbed)
edgetrack_add_test(testbed_pose_bound_test SOURCES pose_bound_test.cpp LIBS edgetrack_testbed
                   LABEL testbed)

# Each reduced preset (presets/ctest/, a few dozen samples) through `edgetrack sweep --check`.
set(testbed_env "EDGETRACK=$<TARGET_FILE:edgetrack>;PRESETS=${PROJECT_SOURCE_DIR}/presets")
foreach(preset repeat distance distance-far rotation)
  add_test(NAME testbed_sweep_${preset}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_check_test.sh ${preset} clean)
  set_tests_properties(testbed_sweep_${preset} PROPERTIES ENVIRONMENT "${testbed_env}"
                                                          LABELS "testbed;e2e" TIMEOUT 600)
endforeach()
# rotation's two positions are the frame's left and right edges, where pitch +-70 is a sheared
# view the locator and the grid refiner must handle (docs/ACCURACY.md, "Corner refinement").
# The targets for tags and tagged objects, as reduced presets (presets/ctest/tag-*,
# cube-turn): tag found in >= 99 % out to 2 m and position RMS <= 1 mm at 1 m; no IPPE flip
# across rotation at 0.5 m; the cube through both full turns (one tracker instance each) with no
# lost frame and error <= 0.5 mm and 0.2 deg; no false tag36h11 detection on empty frames.
foreach(preset tag-distance tag-rotation cube-turn)
  add_test(NAME testbed_sweep_${preset}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_check_test.sh ${preset} clean)
  set_tests_properties(testbed_sweep_${preset} PROPERTIES ENVIRONMENT "${testbed_env}"
                                                          LABELS "testbed;e2e;apriltag" TIMEOUT 600)
endforeach()
# The empty frames get sensor noise and clutter: under the realistic profile.
add_test(NAME testbed_sweep_tag-false
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_check_test.sh tag-false realistic)
set_tests_properties(testbed_sweep_tag-false PROPERTIES ENVIRONMENT "${testbed_env}"
                                                        LABELS "testbed;e2e;apriltag" TIMEOUT 600)
# No board found on the same kind of frames by the default full search.
add_test(NAME testbed_sweep_board-false
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_check_test.sh board-false realistic)
set_tests_properties(testbed_sweep_board-false PROPERTIES ENVIRONMENT "${testbed_env}"
                                                          LABELS "testbed;e2e" TIMEOUT 600)
add_test(NAME testbed_calibrate COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_test.sh)
set_tests_properties(testbed_calibrate PROPERTIES ENVIRONMENT "${testbed_env}"
                                                  LABELS "testbed;e2e" TIMEOUT 600)
