#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The main job: edgetrackd on the synthetic camera (a board moving along a scripted path),
# publishing over LCM, while `edgetrack monitor` prints each pose, the rate, the latency and the
# error against ground truth. Runs inside a private network namespace (see README).
#   DEMO_SECONDS=0 bash tools/demo.sh   runs until Ctrl-C
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${EDGETRACK_BUILD_DIR:-$root/build}
seconds=${DEMO_SECONDS:-20}
config=${DEMO_CONFIG:-$root/config/demo.toml}
bash "$root/tools/build.sh"
exec bash "$root/tools/netns-run.sh" bash -c '
  build=$1 config=$2 seconds=$3
  "$build/apps/edgetrackd" --config "$config" &
  daemon=$!
  trap "kill -TERM $daemon 2>/dev/null; wait $daemon" EXIT
  "$build/apps/edgetrack" monitor --timeout "$seconds"
' demo "$build" "$config" "$seconds"
