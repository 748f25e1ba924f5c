# SPDX-License-Identifier: Apache-2.0
# The Python package (BUILD/python/edgetrack, target edgetrack_python): unit tests of the
# subscriber, and the subscriber and examples against the real daemon over LCM multicast.
set(python_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "PYTHONDONTWRITEBYTECODE=1")
add_test(NAME python_unit_test
         COMMAND ${EDGETRACK_PYTHON3} -m unittest discover -v -s ${CMAKE_CURRENT_SOURCE_DIR}
                 -p "test_*.py")
set_tests_properties(python_unit_test PROPERTIES ENVIRONMENT "${python_env}" LABELS python
                                                 TIMEOUT 120)
add_test(NAME python_lcm_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python_lcm_test.sh)
set(lcm_test_env ${python_env} "PYTHON=${EDGETRACK_PYTHON3}" "EDGETRACKD=$<TARGET_FILE:edgetrackd>"
                 "NETNS_RUN=${PROJECT_SOURCE_DIR}/tools/netns-run.sh"
                 "EXAMPLES=${PROJECT_SOURCE_DIR}/examples/python")
# Heavy on two cores like the other daemon-over-LCM tests, so one at a time with them.
set_tests_properties(python_lcm_test PROPERTIES ENVIRONMENT "${lcm_test_env}" LABELS "python;e2e"
                                                TIMEOUT 300 RUN_SERIAL TRUE)
