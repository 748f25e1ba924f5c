# SPDX-License-Identifier: Apache-2.0
edgetrack_add_test(apps_config_test SOURCES config_test.cpp LIBS edgetrack_app LABEL apps)
edgetrack_add_test(apps_pipeline_test SOURCES pipeline_test.cpp LIBS edgetrack_app LABEL apps)

# Whole-program tests: they run the built programs as a user would.
set(tools_env "EDGETRACKD=$<TARGET_FILE:edgetrackd>;EDGETRACK=$<TARGET_FILE:edgetrack>;"
              "NETNS_RUN=${PROJECT_SOURCE_DIR}/tools/netns-run.sh;"
              "TEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data")
foreach(script cli_errors_test pose_cli_test daemon_lcm_test)
  add_test(NAME apps_${script} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script}.sh)
  set_tests_properties(apps_${script} PROPERTIES ENVIRONMENT "${tools_env}" LABELS "apps;e2e"
                                                 TIMEOUT 300)
endforeach()
# The two LCM tests bind the same multicast port, each in its own namespace; no clash, but they
# are heavy on two cores, so they run one at a time.
set_tests_properties(apps_daemon_lcm_test PROPERTIES RUN_SERIAL TRUE)
