#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The main job: edgetrackd on the synthetic camera (a board moving along a scripted path),
# publishing over LCM, while `edgetrack monitor` prints each pose, the rate, the latency and the
# error against ground truth. Runs inside a private network namespace (see README).
#   DEMO_SECONDS=0 bash tools/demo.sh   runs until Ctrl-C
#   DEMO_CELL=1 bash tools/demo.sh      the 3-camera cell and the fuser instead (tools/demo-cell.sh)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
# Packages: what the programs build and run with, not the test suite's (tools/install-deps.sh).
export EDGETRACK_DEPS=${EDGETRACK_DEPS:-demo}
if [ "${DEMO_CELL:-0}" = 1 ]; then
  exec bash "$root/tools/demo-cell.sh"
fi
build=${EDGETRACK_BUILD_DIR:-$root/build}
seconds=${DEMO_SECONDS:-20}
config=${DEMO_CONFIG:-$root/config/demo.toml}
# Only the two programs the demo runs are built. A new build folder is configured without the tests
# and benchmarks (a shorter configure); tools/test.sh turns them back on in the same folder.
if [ -f "$build/build.ninja" ]; then
  bash "$root/tools/build.sh" -- edgetrackd edgetrack
else
  bash "$root/tools/build.sh" -DEDGETRACK_BUILD_TESTS=OFF -DEDGETRACK_BUILD_BENCHMARKS=OFF \
    -- edgetrackd edgetrack
fi
exec bash "$root/tools/netns-run.sh" bash -c '
  build=$1 config=$2 seconds=$3
  "$build/apps/edgetrackd" --config "$config" &
  daemon=$!
  trap "kill -TERM $daemon 2>/dev/null; wait $daemon" EXIT
  "$build/apps/edgetrack" monitor --timeout "$seconds"
' demo "$build" "$config" "$seconds"
