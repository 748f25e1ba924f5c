#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The multi-camera demo: the synthetic 3-camera cell (config/cell/) on simulated hosts
# (tools/netns-cell.sh): three edgetrackd, one per edge host, and edgetrack-fuser on the master
# host, while `edgetrack monitor` on the master prints camera 0's poses, the fused world-frame
# targets with their error against the world truth, and the fusion status (each camera alive or
# DEAD, its clock offset: camera 1's host runs 50 ms ahead).
#   DEMO_SECONDS=0 bash tools/demo-cell.sh      runs until Ctrl-C
#   DEMO_CELL_HIDDEN=1 bash tools/demo-cell.sh  the board hidden from camera 2 for 3 s of every 12
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${EDGETRACK_BUILD_DIR:-$root/build}
seconds=${DEMO_SECONDS:-30}
camera2=camera2.toml
[ "${DEMO_CELL_HIDDEN:-0}" = 1 ] && camera2=camera2-hidden.toml
if [ -f "$build/build.ninja" ]; then
  bash "$root/tools/build.sh" -- edgetrackd edgetrack edgetrack-fuser
else
  bash "$root/tools/build.sh" -DEDGETRACK_BUILD_TESTS=OFF -DEDGETRACK_BUILD_BENCHMARKS=OFF \
    -- edgetrackd edgetrack edgetrack-fuser
fi
exec bash "$root/tools/netns-cell.sh" --edges 3 bash -c '
  build=$1 cell=$2 seconds=$3 camera2=$4
  pids=()
  trap "kill -TERM \${pids[*]} 2>/dev/null; wait" EXIT
  $CELL_EXEC master "$build/fuser/edgetrack-fuser" --config "$cell/fuser.toml" &
  pids+=($!)
  i=0
  for config in camera0.toml camera1.toml "$camera2"; do
    $CELL_EXEC "edge$i" "$build/apps/edgetrackd" --config "$cell/$config" 2>/dev/null &
    pids+=($!)
    i=$((i + 1))
  done
  $CELL_EXEC master "$build/apps/edgetrack" monitor --timeout "$seconds" \
    --url "udpm://239.255.76.67:7667?ttl=1" --pose-channel EDGETRACK_POSE_CAM0 \
    --status-channel EDGETRACK_STATUS_CAM0 --truth-channel EDGETRACK_TRUTH_CAM0 \
    --world-truth-channel EDGETRACK_WORLD_TRUTH_CAM0
' demo-cell "$build" "$root/config/cell" "$seconds" "$camera2"
