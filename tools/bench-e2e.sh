#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# End-to-end latency: edgetrackd on the synthetic camera publishing over LCM UDP multicast to an
# `edgetrack monitor` process, inside a private network namespace. Prints the monitor's summary:
# frame-available-to-received latency p50, p99 and max over POSES poses (default 600, 20 s at 30 Hz).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${EDGETRACK_BUILD_DIR:-$root/build}
poses=${POSES:-600}
config=${BENCH_CONFIG:-$root/config/demo.toml}
exec bash "$root/tools/netns-run.sh" bash -c '
  build=$1 config=$2 poses=$3
  "$build/apps/edgetrackd" --config "$config" --log-level warn &
  daemon=$!
  trap "kill -TERM $daemon 2>/dev/null; wait $daemon" EXIT
  "$build/apps/edgetrack" monitor --quiet --json --count "$poses" --timeout 300
' bench-e2e "$build" "$config" "$poses"
