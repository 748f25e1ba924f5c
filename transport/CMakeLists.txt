# SPDX-License-Identifier: Apache-2.0
# Transport: LCM message types (C++ and Java bindings generated at build time) and the publisher.

# Debian's LCM 1.3.1 ships no lcm_wrap_types, so the lcm-gen rules are written out here.
set(EDGETRACK_LCM_TYPES lcmt_pose lcmt_status lcmt_truth lcmt_fused_target lcmt_fusion_status
                        lcmt_snapshot)
set(lcm_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(lcm_java_dir ${CMAKE_CURRENT_BINARY_DIR}/java)
set(lcm_files)
set(lcm_cpp_headers)
set(lcm_java_sources)
foreach(type IN LISTS EDGETRACK_LCM_TYPES)
  list(APPEND lcm_files ${CMAKE_CURRENT_SOURCE_DIR}/lcmtypes/${type}.lcm)
  list(APPEND lcm_cpp_headers ${lcm_gen_dir}/edgetrack/${type}.hpp)
  list(APPEND lcm_java_sources ${lcm_java_dir}/src/edgetrack/${type}.java)
endforeach()

# c++11 makes lcm-gen emit int8 constants as static constexpr members instead of enums.
add_custom_command(
  OUTPUT ${lcm_cpp_headers}
  COMMAND ${LCM_GEN} --cpp --cpp-std c++11 --cpp-hpath ${lcm_gen_dir} ${lcm_files}
  DEPENDS ${lcm_files} ${LCM_GEN}
  COMMENT "lcm-gen: C++ bindings for edgetrack LCM types"
  VERBATIM)
add_custom_target(edgetrack_lcm_cpp DEPENDS ${lcm_cpp_headers})

# Header-only target for the generated types: include as "edgetrack/lcmt_pose.hpp". SYSTEM because
# lcm-gen's code does not pass -Wshadow/-Wextra; the dependency makes every consumer wait for it.
add_library(edgetrack_lcmtypes INTERFACE)
target_include_directories(edgetrack_lcmtypes SYSTEM INTERFACE $<BUILD_INTERFACE:${lcm_gen_dir}>
                                                     $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(edgetrack_lcmtypes INTERFACE lcm::lcm)
add_dependencies(edgetrack_lcmtypes edgetrack_lcm_cpp)
# edgetrack::lcmtypes in the -dev package's CMake package (the headers: cmake/packaging.cmake).
set_target_properties(edgetrack_lcmtypes PROPERTIES EXPORT_NAME lcmtypes)
install(TARGETS edgetrack_lcmtypes EXPORT edgetrackTargets COMPONENT dev)

add_library(edgetrack_transport STATIC lcm_bus.cpp publisher.cpp latency_stats.cpp decode.cpp
                                       message_source.cpp udpm_receiver.cpp lcm_log_reader.cpp
                                       snapshot_codec.cpp
                                       status_names.cpp lcm_url.cpp)
target_include_directories(edgetrack_transport PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(edgetrack_transport PUBLIC edgetrack_lcmtypes lcm::lcm edgetrack_common)

# Java bindings in a jar, so lcm-spy can decode our channels (CLASSPATH=edgetrack-lcmtypes.jar).
find_program(EDGETRACK_JAVAC javac)
find_program(EDGETRACK_JAR jar)
find_file(EDGETRACK_LCM_JAR lcm.jar PATHS /usr/share/java /usr/local/share/java)
if(EDGETRACK_JAVAC AND EDGETRACK_JAR AND EDGETRACK_LCM_JAR)
  set(lcm_types_jar ${CMAKE_CURRENT_BINARY_DIR}/edgetrack-lcmtypes.jar)
  add_custom_command(
    OUTPUT ${lcm_types_jar}
    BYPRODUCTS ${lcm_java_sources}
    # Start from empty folders so a type removed from EDGETRACK_LCM_TYPES leaves no stale class.
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${lcm_java_dir}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${lcm_java_dir}/src ${lcm_java_dir}/classes
    COMMAND ${LCM_GEN} --java --jpath ${lcm_java_dir}/src ${lcm_files}
    COMMAND ${EDGETRACK_JAVAC} -nowarn -cp ${EDGETRACK_LCM_JAR} -d ${lcm_java_dir}/classes
            ${lcm_java_sources}
    COMMAND ${EDGETRACK_JAR} cf ${lcm_types_jar} -C ${lcm_java_dir}/classes .
    DEPENDS ${lcm_files} ${LCM_GEN}
    COMMENT "lcm-gen + javac: edgetrack-lcmtypes.jar for lcm-spy"
    VERBATIM)
  add_custom_target(edgetrack_lcm_java ALL DEPENDS ${lcm_types_jar})
else()
  message(STATUS "edgetrack: javac, jar or lcm.jar not found; skipping edgetrack-lcmtypes.jar "
                 "(lcm-spy will not decode edgetrack channels)")
endif()
