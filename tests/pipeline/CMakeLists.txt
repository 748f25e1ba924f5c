# SPDX-License-Identifier: Apache-2.0
edgetrack_add_test(pipeline_test SOURCES pipeline_test.cpp LIBS edgetrack_pipeline LABEL pipeline)
