# SPDX-License-Identifier: Apache-2.0
# One folder of tests per module; each header has its own test file.

# edgetrack_add_test(NAME SOURCES... LIBS ...): a GoogleTest binary whose cases ctest lists one by
# one, labelled with the module it tests.
function(edgetrack_add_test name)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABEL}" DISCOVERY_TIMEOUT 60)
endfunction()

foreach(module common capture sim_source tracker transport fusion calibration pipeline apps fuser testbed deploy python)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

# The fuzz targets (fuzz/) over their seed corpora, in the fuzz build tools/fuzz.sh makes
# (build-fuzz/, clang); skipped where there is none, as in a fresh clone. tools/fuzz.sh fuzzes.
add_test(NAME fuzz_seed_corpora COMMAND bash ${PROJECT_SOURCE_DIR}/tools/fuzz.sh --seeds)
set_tests_properties(fuzz_seed_corpora PROPERTIES LABELS fuzz SKIP_RETURN_CODE 77 TIMEOUT 1200)
