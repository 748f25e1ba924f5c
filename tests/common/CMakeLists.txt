# SPDX-License-Identifier: Apache-2.0
edgetrack_add_test(common_pose_test SOURCES pose_test.cpp LIBS edgetrack_common LABEL common)
edgetrack_add_test(common_camera_model_test SOURCES camera_model_test.cpp LIBS edgetrack_common
                   LABEL common)
edgetrack_add_test(common_tag_layout_test SOURCES tag_layout_test.cpp LIBS edgetrack_common
                   LABEL common)
