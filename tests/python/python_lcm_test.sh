#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# edgetrackd on the synthetic camera publishes over real LCM UDP multicast inside a private network
# namespace; the pure-Python subscriber (edgetrack.subscriber, no LCM module) receives and decodes
# its poses, status and truth, and both Python examples run against it. Negative controls: the
# same check must fail for another target id and on a silent channel.
# Needs EDGETRACKD, NETNS_RUN, PYTHONPATH (BUILD/python), EXAMPLES (examples/python) and PYTHON.
source "$(dirname "$0")/../apps/lib.sh"
if [ "${EDGETRACK_NETNS:-}" != 1 ]; then
  exec bash "$NETNS_RUN" bash "$0" "$@"
fi
here=$(dirname "$0")
PYTHON=${PYTHON:-python3}
export PYTHONDONTWRITEBYTECODE=1
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0"

cp "$(dirname "$0")/../apps/sim-board-daemon.toml" "$tmp/daemon.toml"

"$EDGETRACKD" --config "$tmp/daemon.toml" 2>"$tmp/daemon.err" &
daemon=$!

# The subscriber's own check: content of poses, status and truth, plus injected bad datagrams.
"$PYTHON" "$here/receive_check.py" --count 30 --timeout 120 --inject >"$tmp/check.out" 2>"$tmp/check.err"
rc=$?
if [ $rc -eq 0 ]; then pass "30 poses, status and truth decoded and sane: $(cat "$tmp/check.out")"; else
  fail "receive_check (exit $rc): $(cat "$tmp/check.out")"
  sed 's/^/     | /' "$tmp/check.err" | head -20
  sed 's/^/     | /' "$tmp/daemon.err" | tail -10
fi

# Negative controls: the same check, with one expectation wrong, must fail and say why.
"$PYTHON" "$here/receive_check.py" --count 5 --timeout 60 --target-id 8 >/dev/null 2>"$tmp/neg.err"
rc=$?
if [ $rc -ne 0 ] && grep -q "target_id 7, not 8" "$tmp/neg.err"; then
  pass "negative control: target id 8 expected, the check fails"
else
  fail "negative control (target id) passed: exit $rc $(head -3 "$tmp/neg.err")"
fi
"$PYTHON" "$here/receive_check.py" --count 5 --timeout 3 --pose-channel EDGETRACK_NOTHING \
  >/dev/null 2>"$tmp/neg.err"
rc=$?
if [ $rc -ne 0 ] && grep -q "only 0 of 5 poses" "$tmp/neg.err"; then
  pass "negative control: a silent channel fails the check"
else
  fail "negative control (silent channel) passed: exit $rc $(head -3 "$tmp/neg.err")"
fi

# The examples, as a user runs them.
"$PYTHON" "$EXAMPLES/print_poses.py" --count 10 --timeout 60 >"$tmp/print.out" 2>"$tmp/print.err"
rc=$?
lines=$(grep -cE '^pose +#[0-9]+ +target 7  xyz \[ *-?[0-9.]+ +-?[0-9.]+ +[0-9]{3}\.[0-9]{3}\] mm  rpy \[.*\] deg  latency +[0-9.]+ ms$' \
  "$tmp/print.out")
if [ $rc -eq 0 ] && [ "$lines" -eq 10 ]; then pass "print_poses.py: 10 poses printed"; else
  fail "print_poses.py (exit $rc): $lines well-formed pose lines of 10"
  sed 's/^/     | /' "$tmp/print.out" "$tmp/print.err" | head -20
fi
expect_in "$tmp/print.out" "status  RUNNING" "print_poses.py prints the status"
expect_in "$tmp/print.err" "0 malformed datagrams, 0 undecodable" "print_poses.py: nothing malformed"

"$PYTHON" "$EXAMPLES/sim_loop.py" --duration 3 --rate-hz 200 --print-hz 2 >"$tmp/sim.out" 2>"$tmp/sim.err"
rc=$?
# Lines once poses flow: the target's pose extrapolated to the present.
lines=$(grep -cE 'camera 0 target 7 xyz \[ *-?[0-9.]+ +-?[0-9.]+ +[0-9]{3}\.[0-9]{3}\] mm q \[.*\] extrapolated +[0-9.]+ ms' \
  "$tmp/sim.out")
if [ $rc -eq 0 ] && [ "$lines" -ge 3 ]; then pass "sim_loop.py: $lines extrapolated lines; $(cat "$tmp/sim.err")"; else
  fail "sim_loop.py (exit $rc): $lines extrapolated lines"
  sed 's/^/     | /' "$tmp/sim.out" "$tmp/sim.err" | head -20
fi
if "$PYTHON" - "$tmp/sim.out" <<'PY'
import re, sys
zs = [float(m.group(1)) for m in re.finditer(r"target 7 xyz \[ *\S+ +\S+ +(\S+)\] mm", open(sys.argv[1]).read())]
sys.exit(0 if zs and all(250 <= z <= 350 for z in zs) else 1)
PY
then pass "sim_loop.py: extrapolated z within 250..350 mm"; else
  fail "sim_loop.py: extrapolated z out of range: $(grep -o 'xyz \[[^]]*\]' "$tmp/sim.out" | head -3)"
fi

kill -TERM "$daemon" 2>/dev/null
wait "$daemon"
rc=$?
[ "$rc" = 0 ] && pass "daemon exits 0 on SIGTERM" || fail "daemon exit on SIGTERM: $rc"
finish
