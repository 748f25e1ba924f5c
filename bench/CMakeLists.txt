# SPDX-License-Identifier: Apache-2.0
# Google Benchmark programs; their figures go to docs/BENCHMARKS.md with the command that made them.
find_package(benchmark REQUIRED)
add_executable(tracker_bench tracker_bench.cpp)
target_link_libraries(tracker_bench PRIVATE edgetrack_app benchmark::benchmark)
# AprilTags: frames from the tests' exact tag renderer, compiled in so the bench needs no tests.
add_executable(tag_bench tag_bench.cpp ${PROJECT_SOURCE_DIR}/tests/tracker/tag_image.cpp)
target_include_directories(tag_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/tracker)
target_link_libraries(tag_bench PRIVATE edgetrack_tracker benchmark::benchmark)
# The fusion library's per-message and per-tick calls.
add_executable(fusion_bench fusion_bench.cpp)
target_link_libraries(fusion_bench PRIVATE edgetrack_fusion benchmark::benchmark)
