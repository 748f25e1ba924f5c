# SPDX-License-Identifier: Apache-2.0
# The Python package `edgetrack`: lcm-gen's Python classes for the LCM types plus the pure-Python
# subscriber, assembled in BUILD/python/edgetrack (put BUILD/python on PYTHONPATH to use it there).
set(python_dir ${CMAKE_CURRENT_BINARY_DIR})
set(python_package ${python_dir}/edgetrack)
set(python_sources ${CMAKE_CURRENT_SOURCE_DIR}/edgetrack/__init__.py
                   ${CMAKE_CURRENT_SOURCE_DIR}/edgetrack/subscriber.py)
file(GLOB python_lcm_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/transport/lcmtypes/*.lcm)
set(python_outputs ${python_package}/__init__.py ${python_package}/subscriber.py)
foreach(file IN LISTS python_lcm_files)
  get_filename_component(type ${file} NAME_WE)
  list(APPEND python_outputs ${python_package}/${type}.py)
endforeach()
add_custom_command(
  OUTPUT ${python_outputs}
  # Start from an empty folder: lcm-gen appends its imports to the __init__.py it finds, and a
  # removed .lcm file must leave no stale module.
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${python_package}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${python_package}
  COMMAND ${CMAKE_COMMAND} -E copy ${python_sources} ${python_package}
  COMMAND ${LCM_GEN} --python --ppath ${python_dir} ${python_lcm_files}
  DEPENDS ${python_sources} ${python_lcm_files} ${LCM_GEN}
  COMMENT "lcm-gen: Python package edgetrack"
  VERBATIM)
add_custom_target(edgetrack_python ALL DEPENDS ${python_outputs})

# Debian's interpreter, whose search path the install rules follow and the tests use (another
# python3 earlier on PATH, pyenv's say, does not read Debian's dist-packages); else any python3.
find_program(EDGETRACK_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT EDGETRACK_PYTHON3)
  find_program(EDGETRACK_PYTHON3 python3)
endif()
