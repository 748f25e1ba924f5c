# SPDX-License-Identifier: Apache-2.0
# The tag tests run Debian's libapriltag directly on rendered frames.
if(NOT TARGET PkgConfig::APRILTAG)
  pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
endif()
edgetrack_add_test(renderer_test SOURCES renderer_test.cpp
                   LIBS edgetrack_sim PkgConfig::APRILTAG ${OpenCV_LIBS} LABEL sim_source)
edgetrack_add_test(tag_pattern_test SOURCES tag_pattern_test.cpp
                   LIBS edgetrack_sim PkgConfig::APRILTAG LABEL sim_source)
edgetrack_add_test(tagged_object_test SOURCES tagged_object_test.cpp
                   LIBS edgetrack_sim PkgConfig::APRILTAG ${OpenCV_LIBS} LABEL sim_source)
edgetrack_add_test(trajectory_test SOURCES trajectory_test.cpp LIBS edgetrack_sim LABEL sim_source)
edgetrack_add_test(sim_source_test SOURCES sim_source_test.cpp
                   LIBS edgetrack_sim PkgConfig::APRILTAG LABEL sim_source)
edgetrack_add_test(sensor_model_test SOURCES sensor_model_test.cpp LIBS edgetrack_sim LABEL sim_source)
