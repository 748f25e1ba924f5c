# SPDX-License-Identifier: Apache-2.0
# Deployment: the daemon's systemd pieces, the unit, recording and replay, the Debian package.
edgetrack_add_test(deploy_watchdog_test SOURCES watchdog_test.cpp LIBS edgetrackd_core
                   LABEL deploy)
edgetrack_add_test(deploy_logging_test SOURCES logging_test.cpp LIBS edgetrackd_core LABEL deploy)
edgetrack_add_test(deploy_notifier_test SOURCES notifier_test.cpp LIBS edgetrackd_core
                   LABEL deploy)

find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME deploy_notify_test COMMAND ${Python3_EXECUTABLE}
                                         ${CMAKE_CURRENT_SOURCE_DIR}/notify_test.py
                                         $<TARGET_FILE:edgetrackd>)
add_test(NAME deploy_systemd_unit_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/systemd_unit_test.sh)
set_tests_properties(
  deploy_systemd_unit_test
  PROPERTIES ENVIRONMENT
             "EDGETRACKD=$<TARGET_FILE:edgetrackd>;UNIT=${PROJECT_SOURCE_DIR}/systemd/edgetrackd.service;TEMPLATE=${PROJECT_SOURCE_DIR}/systemd/edgetrackd@.service;EXIT_CODES_H=${PROJECT_SOURCE_DIR}/apps/common/exit_codes.h;FUSER=$<TARGET_FILE:edgetrack-fuser>;FUSER_UNIT=${PROJECT_SOURCE_DIR}/systemd/edgetrack-fuser.service"
             SKIP_RETURN_CODE 77)

if(TARGET edgetrack_lcm_java)
  add_test(NAME deploy_record_replay_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/record_replay_test.sh)
  set_tests_properties(
    deploy_record_replay_test
    PROPERTIES ENVIRONMENT
               "EDGETRACKD=$<TARGET_FILE:edgetrackd>;EDGETRACK=$<TARGET_FILE:edgetrack>;NETNS_RUN=${PROJECT_SOURCE_DIR}/tools/netns-run.sh;LCM_TYPES_JAR=${PROJECT_BINARY_DIR}/transport/edgetrack-lcmtypes.jar;LCM_JAR=${EDGETRACK_LCM_JAR};JAVAC=${EDGETRACK_JAVAC};JAVA=java;JAVA_SRC=${CMAKE_CURRENT_SOURCE_DIR}/java/DumpPoses.java"
               RUN_SERIAL TRUE TIMEOUT 300)
endif()

# Installs the package on this machine and purges it: root only, one at a time.
add_test(NAME deploy_deb_package_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deb_package_test.sh)
set_tests_properties(deploy_deb_package_test
                     PROPERTIES ENVIRONMENT "BUILD_DIR=${PROJECT_BINARY_DIR}" SKIP_RETURN_CODE 77
                                RUN_SERIAL TRUE TIMEOUT 600)
set_tests_properties(deploy_notify_test deploy_systemd_unit_test deploy_deb_package_test
                     PROPERTIES LABELS "deploy;e2e")
if(TARGET edgetrack_lcm_java)
  set_tests_properties(deploy_record_replay_test PROPERTIES LABELS "deploy;e2e")
endif()
set_tests_properties(deploy_notify_test PROPERTIES TIMEOUT 180)

# lcm-spy itself, under Xvfb, in a private network namespace: decodes every edgetrack channel.
if(TARGET edgetrack_lcm_java)
  add_test(NAME deploy_spy_xvfb_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/spy_xvfb_test.sh)
  set_tests_properties(
    deploy_spy_xvfb_test
    PROPERTIES ENVIRONMENT
               "EDGETRACKD=$<TARGET_FILE:edgetrackd>;EDGETRACK=$<TARGET_FILE:edgetrack>;NETNS_RUN=${PROJECT_SOURCE_DIR}/tools/netns-run.sh;LCM_JAR=${EDGETRACK_LCM_JAR};JAVAC=${EDGETRACK_JAVAC};JAVA_SRC_DIR=${CMAKE_CURRENT_SOURCE_DIR}/java;ARTIFACT_DIR=${PROJECT_BINARY_DIR}/artifacts/lcm-spy"
               LABELS "deploy;e2e" SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# The unit under a real systemd as PID 1, in a qemu VM (TCG) whose root is this machine's, shared
# read-only with a tmpfs overlay: the .deb installed there, start, watchdog restart, reload, stop.
add_test(NAME vm_systemd_unit_test COMMAND bash ${PROJECT_SOURCE_DIR}/tests/vm/systemd_vm_test.sh
                                           ${PROJECT_BINARY_DIR})
# It takes 8-9 minutes under TCG on this 2-core machine (boot 30 s, dpkg -i 50 s over 9p, the
# daemon rendering at 2-3 frames/s), too long for the default suite: run it with
#   cmake -DEDGETRACK_VM_SYSTEMD_TEST=ON BUILD && ctest --test-dir BUILD -R vm_systemd_unit_test
# or directly: bash tests/vm/systemd_vm_test.sh BUILD
set_tests_properties(vm_systemd_unit_test PROPERTIES LABELS "deploy;vm" TIMEOUT 600
                                                     # TCG needs both cores to itself.
                                                     RUN_SERIAL TRUE)
if(NOT EDGETRACK_VM_SYSTEMD_TEST)
  set_tests_properties(vm_systemd_unit_test PROPERTIES DISABLED TRUE)
endif()
