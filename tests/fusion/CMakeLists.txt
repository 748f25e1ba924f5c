# SPDX-License-Identifier: Apache-2.0
# Tests of the fusion library; the clock and filter tests count allocations
# (common/alloc_counter.h).
set(counter $<TARGET_OBJECTS:edgetrack_alloc_counter>)
edgetrack_add_test(fusion_extrinsics_test SOURCES extrinsics_test.cpp LIBS edgetrack_fusion
                   LABEL fusion)
edgetrack_add_test(fusion_clock_sync_test SOURCES clock_sync_test.cpp ${counter}
                   LIBS edgetrack_fusion LABEL fusion)
edgetrack_add_test(fusion_pose_filter_test SOURCES pose_filter_test.cpp ${counter}
                   LIBS edgetrack_fusion LABEL fusion)
