# SPDX-License-Identifier: Apache-2.0
# The Python package (BUILD/python/edgetrack, target edgetrack_python): unit tests of the
# subscriber.
set(python_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "PYTHONDONTWRITEBYTECODE=1")
add_test(NAME python_unit_test
         COMMAND ${EDGETRACK_PYTHON3} -m unittest discover -v -s ${CMAKE_CURRENT_SOURCE_DIR}
                 -p "test_*.py")
set_tests_properties(python_unit_test PROPERTIES ENVIRONMENT "${python_env}" LABELS python
                                                       TIMEOUT 120)
