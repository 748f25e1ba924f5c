# SPDX-License-Identifier: Apache-2.0
# edgetrack: camera frames in, 6-DoF poses of patterned targets out over LCM.
cmake_minimum_required(VERSION 3.25)
project(edgetrack VERSION 0.1.0 DESCRIPTION "Embedded edge tracker for model-mediated teleoperation"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(EDGETRACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EDGETRACK_BUILD_TESTS "Build the test suite" ON)
option(EDGETRACK_BUILD_BENCHMARKS "Build the benchmarks (bench/)" ON)
# Warnings are errors in the project's own builds (tools/test.sh, hence CI), not in every user's:
# another compiler version's new warning must not stop someone building a release.
option(EDGETRACK_WERROR "Treat compiler warnings as errors" OFF)

add_compile_options(-Wall -Wextra -Wshadow)
if(EDGETRACK_WERROR)
  add_compile_options(-Werror)
endif()
# ThreadSanitizer cannot share a process with AddressSanitizer, hence a second option.
option(EDGETRACK_TSAN "Build with ThreadSanitizer" OFF)
# libFuzzer targets (fuzz/) under ASan and UBSan; clang only (tools/fuzz.sh builds build-fuzz/).
option(EDGETRACK_FUZZ "Build the libFuzzer targets of fuzz/ (clang, ASan and UBSan)" OFF)
if((EDGETRACK_SANITIZE AND EDGETRACK_TSAN) OR (EDGETRACK_FUZZ AND EDGETRACK_TSAN))
  message(FATAL_ERROR "EDGETRACK_TSAN excludes EDGETRACK_SANITIZE and EDGETRACK_FUZZ")
endif()
if(EDGETRACK_SANITIZE OR EDGETRACK_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(EDGETRACK_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(EDGETRACK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "EDGETRACK_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++-14)")
  endif()
  # Coverage feedback in every library; the fuzz targets link libFuzzer's main themselves.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(toml11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(GLES REQUIRED IMPORTED_TARGET glesv2)

# Debian's LCM ships neither a CMake config nor a pkg-config file usable without glib's headers,
# so find its pieces directly.
find_library(LCM_LIBRARY lcm REQUIRED)
find_path(LCM_INCLUDE_DIR lcm/lcm-cpp.hpp REQUIRED)
find_program(LCM_GEN lcm-gen REQUIRED)
add_library(lcm::lcm UNKNOWN IMPORTED)
set_target_properties(lcm::lcm PROPERTIES IMPORTED_LOCATION "${LCM_LIBRARY}"
                                          INTERFACE_INCLUDE_DIRECTORIES "${LCM_INCLUDE_DIR}")

# Install rules without a COMPONENT belong to the package edgetrack (component runtime); the
# -dev package's name COMPONENT dev (cmake/packaging.cmake).
set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME runtime)
# Libraries go to Debian's multiarch folder (lib/x86_64-linux-gnu) under every prefix, not only
# under /usr as GNUInstallDirs chooses: the package (prefix /usr) and `cmake --install` (/usr/local)
# then lay out alike, and Debian's linker, pkg-config and find_package search both. A
# CMAKE_INSTALL_LIBDIR given on the command line stays; a cache from before this rule, holding
# GNUInstallDirs' "lib", is moved on once.
if(CMAKE_LIBRARY_ARCHITECTURE AND EXISTS /etc/debian_version AND NOT EDGETRACK_LIBDIR_CHOSEN)
  if(NOT DEFINED CACHE{CMAKE_INSTALL_LIBDIR}
     OR (DEFINED CACHE{_GNUInstallDirs_LAST_CMAKE_INSTALL_PREFIX}
         AND "$CACHE{CMAKE_INSTALL_LIBDIR}" STREQUAL "lib"))
    set(CMAKE_INSTALL_LIBDIR lib/${CMAKE_LIBRARY_ARCHITECTURE}
        CACHE PATH "Object code libraries (LIBDIR)" FORCE)
  endif()
  set(EDGETRACK_LIBDIR_CHOSEN ON CACHE INTERNAL "CMAKE_INSTALL_LIBDIR was chosen once")
endif()
include(GNUInstallDirs)

foreach(module common capture sim_source tracker transport fusion calibration pipeline testbed apps fuser examples python)
  add_subdirectory(${module})
endforeach()

include(cmake/packaging.cmake)

if(EDGETRACK_FUZZ)
  enable_testing()
  add_subdirectory(fuzz)
endif()

if(EDGETRACK_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

if(EDGETRACK_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
