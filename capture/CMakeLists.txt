# SPDX-License-Identifier: Apache-2.0
find_package(PkgConfig REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
pkg_check_modules(LIBCAMERA REQUIRED IMPORTED_TARGET libcamera)

add_library(edgetrack_capture STATIC frame.cpp memory_source.cpp supervised_source.cpp)
target_include_directories(edgetrack_capture PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(edgetrack_capture PUBLIC edgetrack_common PRIVATE spdlog::spdlog)

# The V4L2 source and the MJPEG decoder: small on purpose, so that the test programs that run
# inside the VM (tests/vm) carry few shared libraries.
add_library(edgetrack_v4l2 STATIC v4l2_device.cpp v4l2_source.cpp mjpeg_decoder.cpp)
target_link_libraries(edgetrack_v4l2 PUBLIC edgetrack_capture PkgConfig::TURBOJPEG)

# The libcamera source (Debian 12's libcamera 0.0.3). Compiled and its error paths tested here;
# no camera can feed it frames on the build machines.
add_library(edgetrack_libcamera STATIC libcamera_source.cpp)
target_link_libraries(edgetrack_libcamera PUBLIC edgetrack_capture PkgConfig::LIBCAMERA)
