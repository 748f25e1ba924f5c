# SPDX-License-Identifier: Apache-2.0
# Install rules and the Debian package (CPack DEB): programs, the systemd unit, the example
# configuration under /etc/edgetrack, the .lcm definitions, generated C/C++ bindings, the Java jar,
# the Python package.
#
# Paths that depend on the prefix (the unit's ExecStart, /etc versus PREFIX/etc) are decided at
# install time, not configure time, so one build serves both `cmake --install build` (default
# prefix /usr/local) and `cpack -G DEB` (prefix /usr, configuration in /etc).
include(GNUInstallDirs)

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
target_include_directories(edgetrack_lcmtypes_c PUBLIC ${edgetrack_c_dir})
# lcm-gen's C does not pass our warning flags; it is generated, not ours to fix.
target_compile_options(edgetrack_lcmtypes_c PRIVATE -w)
set_target_properties(edgetrack_lcmtypes_c PROPERTIES POSITION_INDEPENDENT_CODE ON)

install(TARGETS edgetrack_lcmtypes_c ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${edgetrack_c_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${edgetrack_gen_dir} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp")
install(FILES ${edgetrack_lcm_files} DESTINATION ${CMAKE_INSTALL_DATADIR}/edgetrack/lcmtypes)
if(TARGET edgetrack_lcm_java)
  install(FILES ${PROJECT_BINARY_DIR}/transport/edgetrack-lcmtypes.jar
          DESTINATION ${CMAKE_INSTALL_DATADIR}/java)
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

# The Debian package.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME edgetrack)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "edgetrack maintainers <edgetrack@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "6-DoF pose tracker for model-mediated teleoperation (camera frames in, poses out over LCM)")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# Libraries linked (OpenCV, LCM, spdlog, libsystemd, EGL...) are found by dpkg-shlibdeps; Mesa's
# software renderer (llvmpipe) is loaded at run time by libEGL, so it is named here.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libegl-mesa0, libgl1-mesa-dri")
# `edgetrack spy` and lcm-logger need these; the daemon does not.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS
    "liblcm-bin, liblcm-java, default-jre-headless | java-runtime-headless, libjchart2d-java")
# python3 for the Python package (the daemon needs none).
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "liblcm-dev, python3")
set(edgetrack_deb_dir ${PROJECT_BINARY_DIR}/debian-control)
file(MAKE_DIRECTORY ${edgetrack_deb_dir})
# dpkg keeps an operator's edits to a conffile across upgrades (and asks before replacing it).
file(WRITE ${edgetrack_deb_dir}/conffiles
     "/etc/edgetrack/edgetrackd.toml\n/etc/edgetrack/fuser.toml\n"
     "/etc/edgetrack/extrinsics/camera0.yaml\n")
file(WRITE ${edgetrack_deb_dir}/postinst
     "#!/bin/sh\nset -e\n# The unit is installed but not enabled: the operator configures first.\n"
     "if [ -d /run/systemd/system ]; then systemctl daemon-reload || true; fi\n")
file(WRITE ${edgetrack_deb_dir}/postrm
     "#!/bin/sh\nset -e\nif [ -d /run/systemd/system ]; then systemctl daemon-reload || true; fi\n")
file(WRITE ${edgetrack_deb_dir}/prerm
     "#!/bin/sh\nset -e\nif [ -d /run/systemd/system ] && [ \"$1\" = remove ]; then\n"
     "  systemctl stop edgetrackd.service || true\nfi\n"
     "# Byte code python3 wrote beside the package's modules; dpkg knows only the modules.\n"
     "rm -rf /usr/lib/python3/dist-packages/edgetrack/__pycache__\n")
file(CHMOD ${edgetrack_deb_dir}/postinst ${edgetrack_deb_dir}/postrm ${edgetrack_deb_dir}/prerm
     PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                 WORLD_EXECUTE)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    "${edgetrack_deb_dir}/conffiles;${edgetrack_deb_dir}/postinst;${edgetrack_deb_dir}/postrm;${edgetrack_deb_dir}/prerm")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
# The build is RelWithDebInfo; the package ships stripped programs.
set(CPACK_STRIP_FILES ON)
include(CPack)
