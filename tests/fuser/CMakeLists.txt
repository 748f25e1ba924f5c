# SPDX-License-Identifier: Apache-2.0
# Tests of edgetrack-fuser: its core and configuration in-process, the client library, and the
# whole program with edgetrackd over LCM in a private network namespace.
set(counter $<TARGET_OBJECTS:edgetrack_alloc_counter>)
edgetrack_add_test(fuser_fusion_core_test SOURCES fusion_core_test.cpp ${counter}
                   LIBS edgetrack_fuser_core LABEL fuser)

# The whole program with edgetrackd, over udpm in a private network namespace.
add_test(NAME fuser_lcm_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuser_lcm_test.sh)
set_tests_properties(
  fuser_lcm_test
  PROPERTIES ENVIRONMENT
             "EDGETRACKD=$<TARGET_FILE:edgetrackd>;EDGETRACK=$<TARGET_FILE:edgetrack>;FUSER=$<TARGET_FILE:edgetrack-fuser>;MASTER_LOOP=$<TARGET_FILE:master_loop>;NETNS_RUN=${PROJECT_SOURCE_DIR}/tools/netns-run.sh"
             LABELS "fuser;e2e" TIMEOUT 300 RUN_SERIAL TRUE)

edgetrack_add_test(fuser_client_test SOURCES fused_target_client_test.cpp ${counter}
                   LIBS edgetrack_fuser_client LABEL fuser)

# The synthetic 3-camera cell on simulated hosts (tools/netns-cell.sh): three edgetrackd, the
# fuser, the world truth, the clock offsets and a camera killed.
add_test(NAME fuser_cell_e2e_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cell_e2e_test.sh)
set_tests_properties(
  fuser_cell_e2e_test
  PROPERTIES ENVIRONMENT
             "EDGETRACKD=$<TARGET_FILE:edgetrackd>;EDGETRACK=$<TARGET_FILE:edgetrack>;FUSER=$<TARGET_FILE:edgetrack-fuser>;NETNS_CELL=${PROJECT_SOURCE_DIR}/tools/netns-cell.sh;CELL_CONFIG=${PROJECT_SOURCE_DIR}/config/cell"
             LABELS "fuser;e2e;cell" TIMEOUT 180 RUN_SERIAL TRUE)
