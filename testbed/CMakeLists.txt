# SPDX-License-Identifier: Apache-2.0
# The virtual test bed: presets (presets/*.toml compiled in), the parallel runner and the reports.
set(testbed_presets repeat distance distance-far rotation rotation-wide calibration tag-distance
                    tag-rotation cube-turn tag-false)
set(preset_inc "")
foreach(name ${testbed_presets})
  set(file ${PROJECT_SOURCE_DIR}/presets/${name}.toml)
  file(READ ${file} text)
  string(APPEND preset_inc "{\"${name}\", R\"preset(${text})preset\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/builtin_presets.inc CONTENT "${preset_inc}"
     @ONLY)

add_library(edgetrack_testbed STATIC preset.cpp sweep_runner.cpp sweep_report.cpp pose_bound.cpp)
target_include_directories(edgetrack_testbed PUBLIC ${PROJECT_SOURCE_DIR}
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(edgetrack_testbed PUBLIC edgetrack_sim edgetrack_tracker edgetrack_common
                                               toml11::toml11 fmt::fmt)
