# SPDX-License-Identifier: Apache-2.0
edgetrack_add_test(apps_config_test SOURCES config_test.cpp LIBS edgetrack_app LABEL apps)
edgetrack_add_test(apps_tag_layout_file_test SOURCES tag_layout_file_test.cpp LIBS edgetrack_app
                   LABEL apps)
edgetrack_add_test(apps_tag_sheet_test SOURCES tag_sheet_test.cpp LIBS edgetrack_app LABEL apps)
edgetrack_add_test(apps_image_file_test SOURCES image_file_test.cpp
                   LIBS edgetrack_app LABEL apps)

# The allocation test interposes malloc, so it is one process, run inside a private network
# namespace (its last case publishes over real LCM UDP multicast).
add_executable(apps_allocation_test allocation_test.cpp)
target_link_libraries(apps_allocation_test PRIVATE edgetrack_app edgetrack_alloc_counter GTest::gtest
                                                   GTest::gtest_main)
add_test(NAME apps_allocation_test
         COMMAND bash ${PROJECT_SOURCE_DIR}/tools/netns-run.sh $<TARGET_FILE:apps_allocation_test>)
set_tests_properties(apps_allocation_test PROPERTIES LABELS "apps" TIMEOUT 300)

# Whole-program tests: they run the built programs as a user would.
set(tools_env "EDGETRACKD=$<TARGET_FILE:edgetrackd>;EDGETRACK=$<TARGET_FILE:edgetrack>;"
              "NETNS_RUN=${PROJECT_SOURCE_DIR}/tools/netns-run.sh;"
              "TEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data;PYTHONPATH=${PROJECT_BINARY_DIR}/python;"
              "PYTHONDONTWRITEBYTECODE=1")
foreach(script cli_errors_test pose_cli_test daemon_lcm_test tags_cli_test monitor_cli_test
               monitor_lcm_test log2csv_test annotate_cli_test progress_cli_test)
  add_test(NAME apps_${script} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script}.sh)
  set_tests_properties(apps_${script} PROPERTIES ENVIRONMENT "${tools_env}" LABELS "apps;e2e"
                                                 TIMEOUT 300)
endforeach()
# The two LCM tests bind the same multicast port, each in its own namespace; no clash, but they
# are heavy on two cores, so they run one at a time.
set_tests_properties(apps_daemon_lcm_test apps_tags_cli_test apps_monitor_lcm_test PROPERTIES
                     RUN_SERIAL TRUE)

# edgetrack view in headless chromium; the screenshot stays in the build folder for CI to keep.
add_test(NAME apps_view_browser_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/view_browser_test.sh)
set_tests_properties(apps_view_browser_test PROPERTIES
                     ENVIRONMENT "${tools_env};ARTIFACTS=${PROJECT_BINARY_DIR}/artifacts"
                     LABELS "apps;e2e" TIMEOUT 300 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
