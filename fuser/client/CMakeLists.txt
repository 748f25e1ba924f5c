# SPDX-License-Identifier: Apache-2.0
# The master's client library: one static archive holding what it needs of fusion/, common/ and
# transport/ (the filter's prediction, poses, checked decoding), so a master links this, LCM and
# fmt only. Installed with its header as <edgetrack/fused_target_client.h>.
find_package(Threads REQUIRED)
add_library(edgetrack_fuser_client STATIC
            fused_target_client.cpp ${PROJECT_SOURCE_DIR}/fusion/pose_filter.cpp
            ${PROJECT_SOURCE_DIR}/common/pose.cpp ${PROJECT_SOURCE_DIR}/transport/decode.cpp
            ${PROJECT_SOURCE_DIR}/transport/lcm_bus.cpp
            ${PROJECT_SOURCE_DIR}/transport/message_source.cpp
            ${PROJECT_SOURCE_DIR}/transport/udpm_receiver.cpp ${PROJECT_SOURCE_DIR}/transport/lcm_url.cpp)
target_include_directories(edgetrack_fuser_client PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(edgetrack_fuser_client PUBLIC edgetrack_lcmtypes Eigen3::Eigen fmt::fmt
                                                    lcm::lcm Threads::Threads)
install(TARGETS edgetrack_fuser_client ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES fused_target_client.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/edgetrack)
