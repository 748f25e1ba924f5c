# SPDX-License-Identifier: Apache-2.0
# libFuzzer targets, one per parser or decoder that input from outside reaches (-DEDGETRACK_FUZZ=ON
# with clang; tools/fuzz.sh builds and runs them). The whole build is compiled with ASan, UBSan
# and libFuzzer's coverage (top-level CMakeLists.txt); each target links only the modules it
# needs, so `cmake --build build-fuzz --target fuzz_all` compiles no more than that.

# The daemon's configuration and layout parsers live in edgetrack_app, which also holds every
# frame source and the pipeline: these two files are compiled here on their own instead.
add_library(edgetrack_fuzz_config STATIC ${PROJECT_SOURCE_DIR}/apps/common/config.cpp
                                         ${PROJECT_SOURCE_DIR}/apps/common/tag_layout_file.cpp)
target_include_directories(edgetrack_fuzz_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(edgetrack_fuzz_config PUBLIC edgetrack_tracker edgetrack_transport
                                                   edgetrack_fusion edgetrack_common
                                                   toml11::toml11 fmt::fmt)

set(EDGETRACK_FUZZ_TARGETS)
# edgetrack_add_fuzzer(NAME SOURCE LIBS...): fuzz_NAME, its seeds in corpus/NAME.
function(edgetrack_add_fuzzer name source)
  add_executable(fuzz_${name} ${source})
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE EDGETRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The seeds only: a crash or leak among them fails; no new inputs are tried (tools/fuzz.sh).
  add_test(NAME fuzz_${name}_seeds
           COMMAND fuzz_${name} -runs=0 ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  set_tests_properties(fuzz_${name}_seeds PROPERTIES LABELS fuzz FIXTURES_REQUIRED fuzz_seeds)
  set(EDGETRACK_FUZZ_TARGETS ${EDGETRACK_FUZZ_TARGETS} fuzz_${name} PARENT_SCOPE)
endfunction()

edgetrack_add_fuzzer(daemon_config daemon_config_fuzz.cpp edgetrack_fuzz_config)
edgetrack_add_fuzzer(tag_layout tag_layout_fuzz.cpp edgetrack_fuzz_config)
edgetrack_add_fuzzer(camera_file camera_file_fuzz.cpp edgetrack_tracker)
edgetrack_add_fuzzer(mjpeg mjpeg_fuzz.cpp edgetrack_v4l2)
edgetrack_add_fuzzer(lcm_decode lcm_decode_fuzz.cpp edgetrack_transport)
edgetrack_add_fuzzer(udpm udpm_fuzz.cpp edgetrack_transport)
edgetrack_add_fuzzer(preset preset_fuzz.cpp edgetrack_testbed)
edgetrack_add_fuzzer(fuser_config fuser_config_fuzz.cpp edgetrack_fuser_core)
edgetrack_add_fuzzer(tracker_checkerboard tracker_fuzz.cpp edgetrack_tracker)
edgetrack_add_fuzzer(tracker_apriltag tracker_fuzz.cpp edgetrack_tracker)
target_compile_definitions(fuzz_tracker_apriltag PRIVATE EDGETRACK_FUZZ_APRILTAG)

# The seed corpora (make_seeds.cpp): the repository's files and generated binary inputs.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FUZZ_TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
add_executable(fuzz_make_seeds make_seeds.cpp ${PROJECT_SOURCE_DIR}/tests/tracker/tag_image.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE edgetrack_tracker edgetrack_transport
                                              PkgConfig::FUZZ_TURBOJPEG)
add_test(NAME fuzz_make_seeds
         COMMAND fuzz_make_seeds ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/corpus)
set_tests_properties(fuzz_make_seeds PROPERTIES LABELS fuzz FIXTURES_SETUP fuzz_seeds)

add_custom_target(fuzz_all DEPENDS ${EDGETRACK_FUZZ_TARGETS} fuzz_make_seeds)
