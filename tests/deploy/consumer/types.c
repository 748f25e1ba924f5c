/* SPDX-License-Identifier: Apache-2.0 */
/* A C program built against the installed edgetrack-dev: encodes and decodes an lcmt_pose. */
#include <edgetrack_lcmt_pose.h>
#include <stdio.h>
#include <string.h>

int main(void) {
  edgetrack_lcmt_pose pose;
  memset(&pose, 0, sizeof pose);
  pose.target_id = 3;
  char buffer[4096];
  const int size = edgetrack_lcmt_pose_encode(buffer, 0, sizeof buffer, &pose);
  edgetrack_lcmt_pose back;
  if (size <= 0 || edgetrack_lcmt_pose_decode(buffer, 0, size, &back) != size) return 1;
  printf("target %d, %d bytes\n", back.target_id, size);
  edgetrack_lcmt_pose_decode_cleanup(&back);
  return 0;
}
