# SPDX-License-Identifier: Apache-2.0
# The master's client library: one static archive holding what it needs of fusion/, common/ and
# transport/ (the filter's prediction, poses, checked decoding), so a master links this, LCM and
# fmt only. Installed with its header as <edgetrack/fused_target_client.h> (package edgetrack-dev).
find_package(Threads REQUIRED)
add_library(edgetrack_fuser_client STATIC
            fused_target_client.cpp ${PROJECT_SOURCE_DIR}/fusion/pose_filter.cpp
            ${PROJECT_SOURCE_DIR}/common/pose.cpp ${PROJECT_SOURCE_DIR}/transport/decode.cpp
            ${PROJECT_SOURCE_DIR}/transport/lcm_bus.cpp
            ${PROJECT_SOURCE_DIR}/transport/message_source.cpp
            ${PROJECT_SOURCE_DIR}/transport/udpm_receiver.cpp ${PROJECT_SOURCE_DIR}/transport/lcm_url.cpp)
target_include_directories(edgetrack_fuser_client PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Eigen is compiled into the archive; the installed header does not include it, so a master's build
# needs none.
target_link_libraries(edgetrack_fuser_client
                      PUBLIC edgetrack_lcmtypes $<BUILD_INTERFACE:Eigen3::Eigen>
                             fmt::fmt lcm::lcm Threads::Threads)
# edgetrack::fuser_client in the -dev package's CMake package (find_package(edgetrack)).
set_target_properties(edgetrack_fuser_client PROPERTIES EXPORT_NAME fuser_client)
install(TARGETS edgetrack_fuser_client EXPORT edgetrackTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
install(FILES fused_target_client.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/edgetrack COMPONENT dev)
