#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# End-to-end latency: edgetrackd on the synthetic camera publishing over LCM UDP multicast to an
# `edgetrack monitor` process, inside a private network namespace. Prints the monitor's summary:
# frame-available-to-received latency p50, p99 and max over POSES poses (default 600, 20 s at 30 Hz).
# BENCH_LOG=FILE also keeps every pose and status line (JSON) in FILE, for tools/e2e_latency.py
# (steady-state figures per target, detection cost). BENCH_TIMEOUT_S (default 300) ends a run
# that publishes fewer poses (no target in view: config/bench-tags-blank.toml).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${EDGETRACK_BUILD_DIR:-$root/build}
poses=${POSES:-600}
config=${BENCH_CONFIG:-$root/config/demo.toml}
log=${BENCH_LOG:-}
timeout=${BENCH_TIMEOUT_S:-300}
exec bash "$root/tools/netns-run.sh" bash -c '
  build=$1 config=$2 poses=$3 log=$4 timeout=$5
  "$build/apps/edgetrackd" --config "$config" --log-level warn &
  daemon=$!
  trap "kill -TERM $daemon 2>/dev/null; wait $daemon" EXIT
  if [ -n "$log" ]; then
    "$build/apps/edgetrack" monitor --json --count "$poses" --timeout "$timeout" | tee "$log" | tail -1
  else
    "$build/apps/edgetrack" monitor --quiet --json --count "$poses" --timeout "$timeout"
  fi
' bench-e2e "$build" "$config" "$poses" "$log" "$timeout"
