# SPDX-License-Identifier: Apache-2.0
# Tests of edgetrack-fuser: its core and configuration in-process, the client library, and the
# whole program with edgetrackd over LCM in a private network namespace.
set(counter ${PROJECT_SOURCE_DIR}/tests/transport/allocation_counter.cpp)
edgetrack_add_test(fuser_fusion_core_test SOURCES fusion_core_test.cpp ${counter}
                   LIBS edgetrack_fuser_core LABEL fuser)
