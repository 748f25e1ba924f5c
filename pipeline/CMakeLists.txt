# SPDX-License-Identifier: Apache-2.0
# The daemon's frame loop: a source's frames through the tracker to the publisher, and the status.
add_library(edgetrack_pipeline STATIC pipeline.cpp)
target_include_directories(edgetrack_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(edgetrack_pipeline PUBLIC edgetrack_capture edgetrack_tracker
                                                edgetrack_transport edgetrack_common)
