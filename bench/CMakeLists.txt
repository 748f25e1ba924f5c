# SPDX-License-Identifier: Apache-2.0
# Google Benchmark programs; their figures go to docs/BENCHMARKS.md with the command that made them.
find_package(benchmark REQUIRED)
add_executable(tracker_bench tracker_bench.cpp)
target_link_libraries(tracker_bench PRIVATE edgetrack_app benchmark::benchmark)
