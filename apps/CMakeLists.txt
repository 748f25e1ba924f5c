# SPDX-License-Identifier: Apache-2.0
find_package(nlohmann_json 3 REQUIRED)

# What both programs share: configuration, the pipeline and its set-up.
add_library(edgetrack_app STATIC common/config.cpp common/pipeline.cpp common/setup.cpp)
target_include_directories(edgetrack_app PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(edgetrack_app PUBLIC edgetrack_sim edgetrack_tracker edgetrack_transport
                                           edgetrack_capture edgetrack_common toml11::toml11
                                           fmt::fmt spdlog::spdlog)
target_compile_definitions(edgetrack_app PUBLIC EDGETRACK_VERSION="${PROJECT_VERSION}")

add_executable(edgetrackd edgetrackd/main.cpp)
target_link_libraries(edgetrackd PRIVATE edgetrack_app CLI11::CLI11)

add_executable(edgetrack edgetrack/main.cpp edgetrack/monitor.cpp edgetrack/pose_command.cpp
                         edgetrack/render_command.cpp)
target_link_libraries(edgetrack PRIVATE edgetrack_app CLI11::CLI11 nlohmann_json::nlohmann_json
                                        ${OpenCV_LIBS})

install(TARGETS edgetrackd edgetrack RUNTIME DESTINATION bin)
