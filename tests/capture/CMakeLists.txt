# SPDX-License-Identifier: Apache-2.0
edgetrack_add_test(capture_memory_source_test SOURCES memory_source_test.cpp
                   LIBS edgetrack_capture LABEL capture)
edgetrack_add_test(capture_frame_source_test SOURCES frame_source_test.cpp
                   LIBS edgetrack_capture LABEL capture)
