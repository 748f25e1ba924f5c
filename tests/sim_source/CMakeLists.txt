# SPDX-License-Identifier: Apache-2.0
edgetrack_add_test(renderer_test SOURCES renderer_test.cpp LIBS edgetrack_sim LABEL sim_source)
edgetrack_add_test(trajectory_test SOURCES trajectory_test.cpp LIBS edgetrack_sim LABEL sim_source)
edgetrack_add_test(sim_source_test SOURCES sim_source_test.cpp LIBS edgetrack_sim LABEL sim_source)
edgetrack_add_test(sensor_model_test SOURCES sensor_model_test.cpp LIBS edgetrack_sim LABEL sim_source)
