#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# edgetrackd on the synthetic camera publishes over real LCM UDP multicast inside a private network
# namespace; `edgetrack monitor`, a separate process, receives poses and checks them against the
# ground truth: at 0.3 m, facing the camera within 30 degrees, at most 0.5 mm and 0.1 degree.
# A negative control (a calibration 2 % off) must make the same check fail.
source "$(dirname "$0")/lib.sh"
if [ "${EDGETRACK_NETNS:-}" != 1 ]; then
  exec bash "$NETNS_RUN" bash "$0" "$@"
fi

cp "$(dirname "$0")/sim-board-daemon.toml" "$tmp/daemon.toml"

# run_pair CONFIG MONITOR-ARGS...: starts the daemon, runs the monitor to completion, stops the
# daemon with SIGTERM; leaves the monitor's exit in $monitor_rc and the daemon's in $daemon_rc.
run_pair() {
  local config=$1
  shift
  "$EDGETRACKD" --config "$config" 2>"$tmp/daemon.err" &
  local daemon=$!
  "$EDGETRACK" monitor --json --timeout 120 "$@" >"$tmp/monitor.out" 2>"$tmp/monitor.err"
  monitor_rc=$?
  kill -TERM "$daemon" 2>/dev/null
  local waited=0
  while kill -0 "$daemon" 2>/dev/null && [ $waited -lt 50 ]; do sleep 0.1; waited=$((waited + 1)); done
  if kill -0 "$daemon" 2>/dev/null; then kill -KILL "$daemon"; daemon_rc=killed; else
    wait "$daemon"; daemon_rc=$?
  fi
}

run_pair "$tmp/daemon.toml" --count 40 --min-poses 40 --check-position-mm 0.5 --check-angle-deg 0.1
summary=$(grep '"type":"summary"' "$tmp/monitor.out")
if [ "$monitor_rc" -eq 0 ]; then pass "40 poses over udpm within 0.5 mm / 0.1 deg: $summary"; else
  fail "monitor check (exit $monitor_rc): $summary $(cat "$tmp/monitor.err")"
  sed 's/^/     | /' "$tmp/daemon.err" | tail -20
fi
[ "$daemon_rc" = 0 ] && pass "daemon exits 0 on SIGTERM" || fail "daemon exit on SIGTERM: $daemon_rc"
expect_in "$tmp/monitor.out" '"state":"RUNNING"' "status channel reports RUNNING"
expect_in "$tmp/daemon.err" "received Terminated, stopping" "daemon logs its shutdown"

# Negative control: fx and fy 2 % too long. Poses are still found but their depth is 2 % off
# (6 mm at 0.3 m), so the very same check must fail.
python3 - "$tmp/cam.yaml" <<'PY'
import math, sys
fy = 540 / math.tan(math.radians(30)) * 1.02
open(sys.argv[1], "w").write(f"""%YAML:1.0
---
image_width: 1920
image_height: 1080
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ {fy!r}, 0., 959.5, 0., {fy!r}, 539.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
""")
PY
sed 's/^\[source\]$/[camera]\ncalibration = "cam.yaml"\n[source]/' "$tmp/daemon.toml" >"$tmp/wrong.toml"
run_pair "$tmp/wrong.toml" --count 10 --min-poses 10 --check-position-mm 0.5 --check-angle-deg 0.1
if [ "$monitor_rc" -ne 0 ] && grep -q "max position error" "$tmp/monitor.err"; then
  pass "negative control: a 2 % calibration error fails the check"
else
  fail "negative control passed the check (exit $monitor_rc): $(grep summary "$tmp/monitor.out")"
fi
# wait_for FILE TEXT: up to 60 s for TEXT to appear in FILE (the log of the daemon $daemon);
# false if it does not, or if the daemon ended without writing it.
wait_for() {
  local waited=0
  until grep -qF -- "$2" "$1"; do
    [ $waited -ge 600 ] && return 1
    kill -0 "$daemon" 2>/dev/null || { grep -qF -- "$2" "$1"; return; }
    sleep 0.1
    waited=$((waited + 1))
  done
}

# Signals without a meaning for the daemon leave it running: SIGPIPE silently, SIGUSR1, SIGUSR2
# and SIGALRM with a log line each. A reload with a file toml11 could not parse (6000 nested [)
# is refused and the running configuration stays; then SIGTERM still stops it with exit 0.
sed 's|^url = .*|url = "memq://"|' "$tmp/daemon.toml" >"$tmp/signals.toml"
"$EDGETRACKD" --config "$tmp/signals.toml" 2>"$tmp/signals.err" &
daemon=$!
if wait_for "$tmp/signals.err" "running:"; then
  kill -PIPE "$daemon"
  for sig in USR1 USR2 ALRM; do kill -"$sig" "$daemon"; done
  for name in "User defined signal 1" "User defined signal 2" "Alarm clock"; do
    wait_for "$tmp/signals.err" "received $name: ignored" &&
      pass "$name logged and ignored" || fail "no log line for $name"
  done
  kill -0 "$daemon" 2>/dev/null && pass "daemon survives SIGPIPE, SIGUSR1, SIGUSR2, SIGALRM" ||
    fail "daemon ended by a signal it should ignore"
  { cat "$tmp/signals.toml"; printf 'x = '; printf '%*s' 6000 '' | tr ' ' '['; } >"$tmp/deep.toml"
  mv "$tmp/deep.toml" "$tmp/signals.toml"
  kill -HUP "$daemon"
  wait_for "$tmp/signals.err" "reload refused" && pass "reload of a 6000-deep file refused" ||
    fail "no refusal logged for the deep file"
  expect_in "$tmp/signals.err" "nested more than 32" "the refusal says why"
  kill -0 "$daemon" 2>/dev/null && pass "daemon survives the refused reload" ||
    fail "daemon ended by the reload"
else
  fail "daemon did not start: $(tail -5 "$tmp/signals.err")"
fi
kill -TERM "$daemon" 2>/dev/null
wait "$daemon"
rc=$?
[ "$rc" = 0 ] && pass "daemon exits 0 on SIGTERM after them" || fail "daemon exit: $rc"
finish
