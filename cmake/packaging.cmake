# SPDX-License-Identifier: Apache-2.0
# Install rules and the Debian packages (CPack DEB, one package per install component):
#   edgetrack (component runtime, every rule without a COMPONENT): the programs and their man pages,
#     the systemd units, the example configuration under /etc/edgetrack, the .lcm definitions, the
#     Java jar, the Python package, the documentation;
#   edgetrack-dev (component dev): the C and C++ headers, the static libraries (the C types, the
#     fuser client), pkg-config files and the CMake package (find_package(edgetrack)).
#
# Paths that depend on the prefix (the unit's ExecStart, /etc versus PREFIX/etc) are decided at
# install time, not configure time, so one build serves both `cmake --install build` (default
# prefix /usr/local) and `cpack -G DEB` (prefix /usr, configuration in /etc).
set(edgetrack_gen_dir ${PROJECT_BINARY_DIR}/transport/gen/edgetrack)
set(edgetrack_lcm_dir ${PROJECT_SOURCE_DIR}/transport/lcmtypes)

# C bindings, for C consumers (the C++ ones are the headers the daemon itself uses).
set(edgetrack_c_dir ${PROJECT_BINARY_DIR}/lcmtypes_c)
set(edgetrack_c_sources)
set(edgetrack_c_headers)
file(GLOB edgetrack_lcm_files CONFIGURE_DEPENDS ${edgetrack_lcm_dir}/*.lcm)
foreach(file IN LISTS edgetrack_lcm_files)
  get_filename_component(type ${file} NAME_WE)
  list(APPEND edgetrack_c_sources ${edgetrack_c_dir}/edgetrack_${type}.c)
  list(APPEND edgetrack_c_headers ${edgetrack_c_dir}/edgetrack_${type}.h)
endforeach()
add_custom_command(
  OUTPUT ${edgetrack_c_sources} ${edgetrack_c_headers}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${edgetrack_c_dir}
  COMMAND ${LCM_GEN} --c --c-cpath ${edgetrack_c_dir} --c-hpath ${edgetrack_c_dir}
          ${edgetrack_lcm_files}
  DEPENDS ${edgetrack_lcm_files} ${LCM_GEN}
  COMMENT "lcm-gen: C bindings for edgetrack LCM types"
  VERBATIM)
add_library(edgetrack_lcmtypes_c STATIC ${edgetrack_c_sources})
target_include_directories(edgetrack_lcmtypes_c PUBLIC $<BUILD_INTERFACE:${edgetrack_c_dir}>
                                                       $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The generated *_publish and *_subscribe call LCM.
target_link_libraries(edgetrack_lcmtypes_c PUBLIC lcm::lcm)
# lcm-gen's C does not pass our warning flags; it is generated, not ours to fix.
target_compile_options(edgetrack_lcmtypes_c PRIVATE -w)
set_target_properties(edgetrack_lcmtypes_c PROPERTIES POSITION_INDEPENDENT_CODE ON
                                                      EXPORT_NAME lcmtypes_c)

install(TARGETS edgetrack_lcmtypes_c EXPORT edgetrackTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
install(FILES ${edgetrack_c_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
install(DIRECTORY ${edgetrack_gen_dir} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev
        FILES_MATCHING PATTERN "*.hpp")
install(FILES ${edgetrack_lcm_files} DESTINATION ${CMAKE_INSTALL_DATADIR}/edgetrack/lcmtypes)
# Java's policy: the jar named with its version, and an unversioned link that class paths name.
if(TARGET edgetrack_lcm_java)
  install(FILES ${PROJECT_BINARY_DIR}/transport/edgetrack-lcmtypes.jar
          DESTINATION ${CMAKE_INSTALL_DATADIR}/java RENAME edgetrack-lcmtypes-${PROJECT_VERSION}.jar)
  install(CODE "
    file(CREATE_LINK edgetrack-lcmtypes-${PROJECT_VERSION}.jar
         \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/java/edgetrack-lcmtypes.jar\"
         SYMBOLIC)
  ")
endif()
# The Python package (python/CMakeLists.txt builds it). EDGETRACK_PYTHON_INSTALL_DIR empty (the
# default) means Debian's places, chosen at install time from the prefix: lib/python3/dist-packages
# under /usr (the Debian package), else lib/python3.X/dist-packages, which Debian's python3
# searches under /usr/local. A relative path is taken under the prefix, an absolute one as is.
set(EDGETRACK_PYTHON_INSTALL_DIR "" CACHE PATH
    "Directory for the Python package edgetrack (empty: Debian's dist-packages for the prefix)")
set(edgetrack_python_versioned lib/python3/dist-packages)
if(EDGETRACK_PYTHON3)
  execute_process(COMMAND ${EDGETRACK_PYTHON3} -c
                          "import sys; print('%d.%d' % sys.version_info[:2])"
                  OUTPUT_VARIABLE edgetrack_python_version OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(edgetrack_python_version MATCHES "^3\\.[0-9]+$")
    set(edgetrack_python_versioned lib/python${edgetrack_python_version}/dist-packages)
  endif()
endif()
install(CODE "
  set(dir \"${EDGETRACK_PYTHON_INSTALL_DIR}\")
  if(dir STREQUAL \"\")
    if(CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
      set(dir lib/python3/dist-packages)
    else()
      set(dir ${edgetrack_python_versioned})
    endif()
  endif()
  if(NOT IS_ABSOLUTE \"\${dir}\")
    set(dir \"\${CMAKE_INSTALL_PREFIX}/\${dir}\")
  endif()
  file(INSTALL DESTINATION \"\${dir}\" TYPE DIRECTORY
       FILES \"${PROJECT_BINARY_DIR}/python/edgetrack\" FILES_MATCHING PATTERN \"*.py\"
       PATTERN __pycache__ EXCLUDE)
")
install(FILES README.md docs/DESIGN.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(PROGRAMS examples/python/print_poses.py examples/python/sim_loop.py
        DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples/python)
# Ready-made tagged-object layouts, for `kind = "tag_bundle"` and `edgetrack print-tags`.
install(FILES presets/objects/cube50.toml presets/objects/plate3.toml
        DESTINATION ${CMAKE_INSTALL_DATADIR}/edgetrack/objects)
install(FILES systemd/examples/99-edgetrack-camera.rules systemd/examples/realtime.conf
              systemd/examples/camera.conf
        DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)

# The unit and the example configuration: ExecStart and --config follow the install prefix; with
# prefix /usr the configuration goes to /etc (the FHS place), otherwise to PREFIX/etc.
install(CODE "
  if(CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
    set(edgetrack_etc /etc/edgetrack)
  else()
    set(edgetrack_etc \${CMAKE_INSTALL_PREFIX}/etc/edgetrack)
  endif()
  # The unit and its per-camera template (edgetrackd@NAME reads /etc/edgetrack/NAME.toml).
  # edgetrack-fuser's unit (the master side) likewise.
  foreach(name edgetrackd.service edgetrackd@.service edgetrack-fuser.service)
    file(READ \"${PROJECT_SOURCE_DIR}/systemd/\${name}\" unit)
    string(REPLACE \"/usr/bin/edgetrackd\" \"\${CMAKE_INSTALL_PREFIX}/bin/edgetrackd\" unit \"\${unit}\")
    string(REPLACE \"/usr/bin/edgetrack-fuser\" \"\${CMAKE_INSTALL_PREFIX}/bin/edgetrack-fuser\"
           unit \"\${unit}\")
    string(REPLACE \"/etc/edgetrack/\" \"\${edgetrack_etc}/\" unit \"\${unit}\")
    string(REPLACE \"/usr/share/doc/edgetrack/\" \"\${CMAKE_INSTALL_PREFIX}/share/doc/edgetrack/\"
           unit \"\${unit}\")
    file(WRITE \"${PROJECT_BINARY_DIR}/install/\${name}\" \"\${unit}\")
    file(INSTALL DESTINATION \"\${CMAKE_INSTALL_PREFIX}/lib/systemd/system\" TYPE FILE
         FILES \"${PROJECT_BINARY_DIR}/install/\${name}\")
  endforeach()
  file(INSTALL DESTINATION \"\${edgetrack_etc}\" TYPE FILE
       FILES \"${PROJECT_SOURCE_DIR}/config/edgetrackd.toml\" \"${PROJECT_SOURCE_DIR}/config/fuser.toml\")
  file(INSTALL DESTINATION \"\${edgetrack_etc}/extrinsics\" TYPE FILE
       FILES \"${PROJECT_SOURCE_DIR}/config/extrinsics/camera0.yaml\")
")

# `edgetrack sweep --plot` runs it from here (the program looks in DATADIR/edgetrack, next to
# itself, then in the source tree).
install(PROGRAMS tools/plot_sweep.py DESTINATION ${CMAKE_INSTALL_DATADIR}/edgetrack)

# Man pages, from each program's own --help by help2man: they cannot drift from the programs.
# edgetrack's page lists every subcommand's --help under COMMANDS.
find_program(EDGETRACK_HELP2MAN help2man)
set(edgetrack_man_dir ${PROJECT_BINARY_DIR}/man)
set(edgetrack_man_pages)
if(EDGETRACK_HELP2MAN)
  set(edgetrack_man_name_edgetrackd "6-DoF pose tracker daemon: camera frames in, poses out over LCM")
  set(edgetrack_man_name_edgetrack "tools for the edgetrack pose tracker")
  set(edgetrack_man_name_edgetrack-fuser "fuses edgetrackd poses of several cameras in the world frame")
  foreach(program edgetrackd edgetrack edgetrack-fuser)
    set(page ${edgetrack_man_dir}/${program}.1.gz)
    set(include ${PROJECT_SOURCE_DIR}/packaging/man/${program}.h2m)
    set(subcommands OFF)
    if(program STREQUAL "edgetrack")
      set(subcommands ON)
    endif()
    add_custom_command(
      OUTPUT ${page}
      COMMAND ${CMAKE_COMMAND} -DHELP2MAN=${EDGETRACK_HELP2MAN} -DPROGRAM=$<TARGET_FILE:${program}>
              "-DNAME=${edgetrack_man_name_${program}}" -DSECTION=1 -DOUTPUT=${page}
              -DINCLUDE=${include} -DSUBCOMMANDS=${subcommands}
              -P ${PROJECT_SOURCE_DIR}/packaging/man_page.cmake
      DEPENDS ${program} ${include} ${PROJECT_SOURCE_DIR}/packaging/man_page.cmake
      COMMENT "help2man: ${program}.1"
      VERBATIM)
    list(APPEND edgetrack_man_pages ${page})
  endforeach()
  add_custom_target(edgetrack_man ALL DEPENDS ${edgetrack_man_pages})
  install(FILES ${edgetrack_man_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
else()
  message(STATUS "edgetrack: help2man not found; no man pages (apt install help2man)")
endif()

# The maintainer's address in the packages and their changelogs: a project address, not a
# person's; example.org is reserved for that use (RFC 2606) and lintian takes its domain as valid,
# where it refuses localhost.
set(EDGETRACK_DEB_MAINTAINER "edgetrack maintainers <edgetrack@example.org>"
    CACHE STRING "Maintainer field of the Debian packages")

# Each package's /usr/share/doc/PACKAGE: the copyright (DEP-5) and the Debian changelog, generated
# from CHANGELOG.md (changelog.gz: the version has no Debian revision, so the packages are native).
set(edgetrack_deb_doc ${PROJECT_BINARY_DIR}/debian-doc)
add_custom_command(
  OUTPUT ${edgetrack_deb_doc}/changelog.gz
  COMMAND ${CMAKE_COMMAND} -E make_directory ${edgetrack_deb_doc}
  COMMAND ${EDGETRACK_PYTHON3} ${PROJECT_SOURCE_DIR}/packaging/debian_changelog.py
          ${PROJECT_SOURCE_DIR}/CHANGELOG.md edgetrack ${PROJECT_VERSION}
          ${EDGETRACK_DEB_MAINTAINER} ${edgetrack_deb_doc}/changelog
  COMMAND gzip -9nf ${edgetrack_deb_doc}/changelog
  DEPENDS ${PROJECT_SOURCE_DIR}/CHANGELOG.md ${PROJECT_SOURCE_DIR}/packaging/debian_changelog.py
  COMMENT "Debian changelog from CHANGELOG.md"
  VERBATIM)
add_custom_target(edgetrack_deb_changelog ALL DEPENDS ${edgetrack_deb_doc}/changelog.gz)
install(FILES packaging/copyright ${edgetrack_deb_doc}/changelog.gz
        DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/edgetrack)
install(FILES packaging/copyright ${edgetrack_deb_doc}/changelog.gz
        DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/edgetrack-dev COMPONENT dev)
install(FILES packaging/lintian/edgetrack DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/lintian/overrides)

# The -dev package: pkg-config files and a CMake package, for a master's build:
#   find_package(edgetrack REQUIRED)  target_link_libraries(master PRIVATE edgetrack::fuser_client)
#   pkg-config --cflags --libs edgetrack-fuser-client
# The .pc files name absolute paths under the prefix of the install (decided at install time, like
# the unit's); the CMake package finds itself relative to where it lies.
install(EXPORT edgetrackTargets NAMESPACE edgetrack:: FILE edgetrackTargets.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/edgetrack COMPONENT dev)
include(CMakePackageConfigHelpers)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/install/edgetrackConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES packaging/edgetrackConfig.cmake.in RENAME edgetrackConfig.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/edgetrack COMPONENT dev)
install(FILES ${PROJECT_BINARY_DIR}/install/edgetrackConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/edgetrack COMPONENT dev)
install(CODE "
  foreach(name edgetrack-fuser-client edgetrack-lcmtypes)
    file(READ \"${PROJECT_SOURCE_DIR}/packaging/\${name}.pc.in\" pc)
    set(prefix \"\${CMAKE_INSTALL_PREFIX}\")
    set(libdir \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}\")
    set(includedir \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_INCLUDEDIR}\")
    set(version ${PROJECT_VERSION})
    string(CONFIGURE \"\${pc}\" pc @ONLY)
    file(WRITE \"${PROJECT_BINARY_DIR}/install/\${name}.pc\" \"\${pc}\")
    file(INSTALL DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig\"
         TYPE FILE FILES \"${PROJECT_BINARY_DIR}/install/\${name}.pc\")
  endforeach()
" COMPONENT dev)

# What dh_strip does beyond cpack's strip (CPACK_STRIP_FILES, below): the static libraries lose
# their debug information, the programs the .comment section (compiler versions).
if(CMAKE_STRIP)
  install(CODE "
    if(CMAKE_INSTALL_DO_STRIP)
      foreach(lib edgetrack_fuser_client edgetrack_lcmtypes_c)
        execute_process(COMMAND \"${CMAKE_STRIP}\" --strip-debug --remove-section=.comment
          \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/lib\${lib}.a\")
      endforeach()
    endif()
  " COMPONENT dev)
  install(CODE "
    if(CMAKE_INSTALL_DO_STRIP)
      foreach(program edgetrackd edgetrack edgetrack-fuser)
        execute_process(COMMAND \"${CMAKE_STRIP}\" --remove-section=.comment
          \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/\${program}\")
      endforeach()
    endif()
  ")
endif()

# The Debian packages, one per component.
set(CPACK_GENERATOR DEB)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev)
set(CPACK_PACKAGE_NAME edgetrack)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "${EDGETRACK_DEB_MAINTAINER}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME edgetrack)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME edgetrack-dev)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SECTION science)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
# The first line is the synopsis, the rest the extended description (cpack indents it). CPackDeb
# would put the one CPACK_PACKAGE_DESCRIPTION_SUMMARY (else the project's description) in front of
# both packages' descriptions unless it is CPack's default: it is left at that default, which no
# package shows, so each package's own first line is its synopsis.
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${CMAKE_PROJECT_NAME} built using CMake")
set(CPACK_DEBIAN_RUNTIME_DESCRIPTION
    "6-DoF pose tracker: camera frames in, poses out over LCM
edgetrack is the daemon on the remote side of model-mediated teleoperation: it
reads camera frames (V4L2, libcamera or a synthetic camera), finds patterned
targets in them (checkerboards, AprilTags, objects with tags on every side)
and publishes their 6-DoF poses, with covariance and latency, over LCM to the
teleoperation master, which keeps its local physics simulation told where the
remote objects are.
.
This package holds the daemon edgetrackd with its systemd units (one service,
a per-camera template), the command-line tool edgetrack (monitor, calibrate,
pose, render, bench, sweep, spy, log2csv), the master-side daemon
edgetrack-fuser, the annotated configuration in /etc/edgetrack, the LCM type
definitions, their Java bindings (for lcm-spy) and the Python package
edgetrack.")
set(CPACK_DEBIAN_DEV_DESCRIPTION
    "6-DoF pose tracker: development files for teleoperation masters
edgetrack publishes 6-DoF poses of camera-tracked targets over LCM;
edgetrack-fuser fuses several cameras' poses into one world-frame state per
target.
.
This package holds what a master's build needs: the C and C++ headers of the
LCM message types with the static C library, the fuser client library (the
latest fused state of each target, predicted to any time without locks or
allocation), pkg-config files (edgetrack-fuser-client, edgetrack-lcmtypes)
and a CMake package (find_package(edgetrack), target edgetrack::fuser_client).")
# Libraries linked (OpenCV, LCM, spdlog, libsystemd, EGL...) are found by dpkg-shlibdeps; Mesa's
# software renderer (llvmpipe) is loaded at run time by libEGL, so it is named here.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS "libegl-mesa0, libgl1-mesa-dri")
# `edgetrack spy` and lcm-logger need these; `edgetrack sweep --plot` matplotlib; the daemon none.
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS
    "liblcm-bin, liblcm-java, default-jre-headless | java-runtime-headless, libjchart2d-java, python3-matplotlib")
# python3 for the Python package (the daemon needs none).
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SUGGESTS "edgetrack-dev, python3")
# The libraries link LCM and fmt (their link files and, for find_package, fmt's CMake package).
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS "liblcm-dev, libfmt-dev")
set(CPACK_DEBIAN_DEV_PACKAGE_SUGGESTS "edgetrack, pkg-config, cmake")
# dpkg keeps an operator's edits to a conffile across upgrades (and asks before replacing it).
# The maintainer scripts are dh_installsystemd's, written out (packaging/postinst).
set(CPACK_DEBIAN_RUNTIME_PACKAGE_CONTROL_EXTRA
    "${PROJECT_SOURCE_DIR}/packaging/conffiles;${PROJECT_SOURCE_DIR}/packaging/postinst;${PROJECT_SOURCE_DIR}/packaging/postrm;${PROJECT_SOURCE_DIR}/packaging/prerm")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
# The build is RelWithDebInfo; the packages ship stripped programs.
set(CPACK_STRIP_FILES ON)
include(CPack)
