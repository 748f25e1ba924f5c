# SPDX-License-Identifier: Apache-2.0
# edgetrack-fuser, the master side: every camera's poses fused into one world-frame state per
# target, and the client library the master's control loop predicts from.

# The daemon's core (configuration, routing, clocks, filters, messages), a library for the tests.
add_library(edgetrack_fuser_core STATIC fuser_config.cpp fusion_core.cpp)
target_include_directories(edgetrack_fuser_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(edgetrack_fuser_core PUBLIC edgetrack_fusion edgetrack_transport
                                                  toml11::toml11 fmt::fmt)

add_executable(edgetrack-fuser main.cpp)
target_link_libraries(edgetrack-fuser PRIVATE edgetrack_fuser_core edgetrack_daemon CLI11::CLI11)
target_compile_definitions(edgetrack-fuser PRIVATE EDGETRACK_VERSION="${PROJECT_VERSION}")
install(TARGETS edgetrack-fuser RUNTIME DESTINATION bin)

add_subdirectory(client)
