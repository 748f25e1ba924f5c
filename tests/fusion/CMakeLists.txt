# SPDX-License-Identifier: Apache-2.0
# Tests of the fusion library; the clock and filter tests count allocations with the transport tests' counter.
set(counter ${PROJECT_SOURCE_DIR}/tests/transport/allocation_counter.cpp)
edgetrack_add_test(fusion_extrinsics_test SOURCES extrinsics_test.cpp LIBS edgetrack_fusion
                   LABEL fusion)
edgetrack_add_test(fusion_clock_sync_test SOURCES clock_sync_test.cpp ${counter}
                   LIBS edgetrack_fusion LABEL fusion)
edgetrack_add_test(fusion_pose_filter_test SOURCES pose_filter_test.cpp ${counter}
                   LIBS edgetrack_fusion LABEL fusion)
