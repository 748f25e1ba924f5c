# SPDX-License-Identifier: Apache-2.0
add_library(edgetrack_common STATIC pose.cpp clock.cpp camera_model.cpp tag_layout.cpp text_file.cpp)
target_include_directories(edgetrack_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(edgetrack_common PUBLIC Eigen3::Eigen fmt::fmt toml11::toml11)

# Replaces malloc for a whole program (alloc_counter.h): linked into the benchmark tool and the
# tests that count allocations, never into the daemon.
add_library(edgetrack_alloc_counter OBJECT alloc_counter.cpp)
target_include_directories(edgetrack_alloc_counter PUBLIC ${PROJECT_SOURCE_DIR})
if(EDGETRACK_SANITIZE OR EDGETRACK_TSAN OR EDGETRACK_FUZZ)
  # The sanitizer's malloc stays: the counter counts nothing (alloc_counter.cpp).
  target_compile_definitions(edgetrack_alloc_counter PRIVATE EDGETRACK_NO_ALLOC_COUNTER)
endif()

# cv::FileStorage behind the bounds and scans its parsers need (camera files, extrinsics files).
add_library(edgetrack_file_storage STATIC file_storage.cpp)
target_link_libraries(edgetrack_file_storage PUBLIC edgetrack_common opencv_core PRIVATE fmt::fmt)
