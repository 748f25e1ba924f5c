# SPDX-License-Identifier: Apache-2.0
find_package(nlohmann_json 3 REQUIRED)

# What both programs share: configuration and the set-up of a pipeline from it.
add_library(edgetrack_app STATIC common/config.cpp common/tag_layout_file.cpp common/tag_sheet.cpp
                                 common/setup.cpp common/bench_frames.cpp common/image_file.cpp
                                 common/annotate.cpp common/snapshot_worker.cpp)
target_include_directories(edgetrack_app PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(edgetrack_app PUBLIC edgetrack_pipeline edgetrack_sim edgetrack_tracker
                                           edgetrack_transport edgetrack_capture edgetrack_v4l2
                                           edgetrack_libcamera edgetrack_fusion edgetrack_common
                                           toml11::toml11
                                           fmt::fmt spdlog::spdlog)
target_compile_definitions(edgetrack_app PUBLIC EDGETRACK_VERSION="${PROJECT_VERSION}")

# What every daemon of the project shares with systemd (notify, the progress watchdog, journald
# logging, signals as a signalfd), on nothing of the pipeline: edgetrack-fuser links it too.
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
add_library(edgetrack_daemon STATIC edgetrackd/notifier.cpp edgetrackd/watchdog.cpp
                                    edgetrackd/logging.cpp edgetrackd/signal_fd.cpp)
target_include_directories(edgetrack_daemon PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(edgetrack_daemon PUBLIC PkgConfig::LIBSYSTEMD fmt::fmt spdlog::spdlog)

# edgetrackd's own pieces (real time, reload sessions), a library so that tests/deploy can link
# them.
add_library(edgetrackd_core STATIC edgetrackd/realtime.cpp edgetrackd/session.cpp)
target_link_libraries(edgetrackd_core PUBLIC edgetrack_daemon edgetrack_app)

add_executable(edgetrackd edgetrackd/main.cpp)
target_link_libraries(edgetrackd PRIVATE edgetrackd_core CLI11::CLI11)

add_executable(edgetrack edgetrack/main.cpp edgetrack/monitor.cpp edgetrack/pose_command.cpp
                         edgetrack/bench_command.cpp $<TARGET_OBJECTS:edgetrack_alloc_counter>
                         edgetrack/render_command.cpp edgetrack/spy_command.cpp
                         edgetrack/log2csv_command.cpp edgetrack/sweep_command.cpp
                         edgetrack/calibrate_command.cpp edgetrack/list_cameras_command.cpp
                         edgetrack/print_tags_command.cpp edgetrack/extrinsics_command.cpp
                         edgetrack/view_command.cpp edgetrack/view_state.cpp
                         ${PROJECT_BINARY_DIR}/generated/apps/edgetrack/view_page.h)
# edgetrack view's page, compiled in: the program serves it with no file beside it.
add_custom_command(
  OUTPUT ${PROJECT_BINARY_DIR}/generated/apps/edgetrack/view_page.h
  COMMAND ${CMAKE_COMMAND} -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/edgetrack/view/index.html
          -DOUTPUT=${PROJECT_BINARY_DIR}/generated/apps/edgetrack/view_page.h -DNAME=kViewPage -P
          ${PROJECT_SOURCE_DIR}/cmake/embed_file.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/edgetrack/view/index.html
          ${PROJECT_SOURCE_DIR}/cmake/embed_file.cmake
  COMMENT "Embedding edgetrack view's page"
  VERBATIM)
# Included as "apps/edgetrack/view_page.h"; not under apps/ of the build folder, where the
# program itself is apps/edgetrack.
target_include_directories(edgetrack PRIVATE ${PROJECT_BINARY_DIR}/generated)
# Debian builds cpp-httplib as a shared library (libcpp-httplib0.11), found with pkg-config.
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(edgetrack PRIVATE PkgConfig::CPP_HTTPLIB)
include(GNUInstallDirs)
target_compile_definitions(edgetrack PRIVATE
                           EDGETRACK_INSTALL_JAVA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/java"
                           EDGETRACK_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}")
target_link_libraries(edgetrack PRIVATE edgetrack_app edgetrack_calibration CLI11::CLI11 nlohmann_json::nlohmann_json
                                        ${OpenCV_LIBS})

# The test bed (testbed/): `edgetrack sweep` and `edgetrack calibrate`; --plot finds
# plot_sweep.py where it is installed (share/edgetrack), else in the source tree's tools/.
target_link_libraries(edgetrack PRIVATE edgetrack_testbed)
target_compile_definitions(edgetrack PRIVATE EDGETRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

install(TARGETS edgetrackd edgetrack RUNTIME DESTINATION bin)
