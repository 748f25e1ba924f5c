#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# RSS soak: edgetrackd on the synthetic camera at its maximum rate (realtime = false) publishing
# over LCM to an `edgetrack monitor` process in a private network namespace; samples the daemon's
# VmRSS every PERIOD_S seconds after WARMUP_S and prints first/last/min/max and the growth.
# SOAK_S (default 600) is the measured span after warm-up. Samples go to SOAK_LOG if set.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${EDGETRACK_BUILD_DIR:-$root/build}
soak=${SOAK_S:-600}
warmup=${WARMUP_S:-30}
period=${PERIOD_S:-5}
log=${SOAK_LOG:-/dev/null}
base=${SOAK_CONFIG:-$root/config/demo.toml}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The demo's config, unpaced: frames come as fast as the renderer makes them.
grep -v '^realtime' "$base" | sed 's/^\[source\.sim\]$/[source.sim]\nrealtime = false/' \
  >"$work/soak.toml"
grep -q '^realtime = false' "$work/soak.toml" || {
  echo "soak.sh: no [source.sim] table in $base" >&2
  exit 64
}
exec bash "$root/tools/netns-run.sh" bash -c '
  set -euo pipefail
  build=$1 config=$2 soak=$3 warmup=$4 period=$5 log=$6 work=$7
  "$build/apps/edgetrackd" --config "$config" --log-level warn &
  daemon=$!
  "$build/apps/edgetrack" monitor --quiet --json --timeout $((soak + warmup + 10)) \
    >"$work/monitor.json" &
  monitor=$!
  trap "kill -TERM $daemon $monitor 2>/dev/null || true; wait $daemon 2>/dev/null || true" EXIT
  rss() { awk "/^VmRSS:/ {print \$2}" "/proc/$daemon/status"; }
  ticks() { awk "{print \$14 + \$15}" "/proc/$daemon/stat"; }
  sleep "$warmup"
  kill -0 "$daemon" || { echo "soak.sh: edgetrackd died during warm-up" >&2; exit 1; }
  hz=$(getconf CLK_TCK)
  t0=$(date +%s.%N)
  c0=$(ticks)
  : >"$work/rss"
  end=$(( $(date +%s) + soak ))
  while [ "$(date +%s)" -lt "$end" ]; do
    kill -0 "$daemon" || { echo "soak.sh: edgetrackd died" >&2; exit 1; }
    echo "$(date +%s) $(rss)" | tee -a "$log" >>"$work/rss"
    sleep "$period"
  done
  echo "$(date +%s) $(rss)" >>"$work/rss"
  c1=$(ticks)
  t1=$(date +%s.%N)
  kill -TERM "$monitor" 2>/dev/null || true
  wait "$monitor" || true
  awk -v c0="$c0" -v c1="$c1" -v hz="$hz" -v t0="$t0" -v t1="$t1" "
    NR == 1 { first = \$2; min = \$2; max = \$2 }
    { last = \$2; if (\$2 < min) min = \$2; if (\$2 > max) max = \$2; n++ }
    END {
      printf \"edgetrackd VmRSS over %.0f s after warm-up, %d samples: first %d kB, last %d kB, \" \
             \"min %d kB, max %d kB, growth (last - first) %d kB, max - min %d kB\n\",
             t1 - t0, n, first, last, min, max, last - first, max - min
      printf \"edgetrackd CPU over the same span: %.1f %% of a core\n\", 100 * (c1 - c0) / hz / (t1 - t0)
    }" "$work/rss"
  echo "monitor summary: $(tail -n 1 "$work/monitor.json")"
' soak "$build" "$work/soak.toml" "$soak" "$warmup" "$period" "$log" "$work"
