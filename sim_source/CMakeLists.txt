# SPDX-License-Identifier: Apache-2.0
# The synthetic camera: an EGL/GLES ray-casting renderer, target trajectories and a FrameSource.
# Debian's libapriltag ships a pkg-config file; its headers live in <apriltag/...>.
if(NOT TARGET PkgConfig::APRILTAG)
  pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
endif()
# The renderer's GLSL lives in shaders/; each file becomes a constant kShader_<name>_<ext> (a raw
# string starting with a newline, as the shaders were written inline) in a generated header.
set(shader_inc "")
foreach(shader fullscreen.vert corner.vert board.frag)
  set(file ${CMAKE_CURRENT_SOURCE_DIR}/shaders/${shader})
  file(READ ${file} text)
  string(REPLACE "." "_" symbol ${shader})
  string(APPEND shader_inc "constexpr const char* kShader_${symbol} = R\"glsl(\n${text})glsl\";\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/sim_source_shaders.inc CONTENT "${shader_inc}"
     @ONLY)

add_library(edgetrack_sim STATIC renderer.cpp tag_pattern.cpp tagged_object.cpp trajectory.cpp
                                 sim_source.cpp sensor_model.cpp)
target_include_directories(edgetrack_sim PUBLIC ${PROJECT_SOURCE_DIR}
                           PRIVATE ${OpenCV_INCLUDE_DIRS} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(edgetrack_sim PUBLIC edgetrack_capture edgetrack_common
                                     PRIVATE PkgConfig::EGL PkgConfig::GLES PkgConfig::APRILTAG
                                             ${OpenCV_LIBS} fmt::fmt)
