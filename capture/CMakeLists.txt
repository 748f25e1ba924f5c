# SPDX-License-Identifier: Apache-2.0
add_library(edgetrack_capture STATIC frame.cpp memory_source.cpp)
target_include_directories(edgetrack_capture PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(edgetrack_capture PUBLIC edgetrack_common)
