# SPDX-License-Identifier: Apache-2.0
# Examples for users of the installed libraries, built with everything else so they keep working.
# master_loop includes <edgetrack/fused_target_client.h> as an installed program would.
set(example_include ${CMAKE_CURRENT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${example_include}/edgetrack)
configure_file(${PROJECT_SOURCE_DIR}/fuser/client/fused_target_client.h
               ${example_include}/edgetrack/fused_target_client.h COPYONLY)
add_executable(master_loop master_loop.cpp)
target_include_directories(master_loop PRIVATE ${example_include})
target_link_libraries(master_loop PRIVATE edgetrack_fuser_client)
