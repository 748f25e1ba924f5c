#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Recording and replay, and the Java types against the C++ ones, on real messages from the daemon:
# edgetrackd publishes over udpm inside a private network namespace while lcm-logger records;
# `edgetrack log2csv` turns the log into a CSV; a Java program using the generated classes over
# lcm.jar decodes the same log and must give the same numbers; lcm-logplayer replays the log to a
# second lcm-logger (a subscriber) whose log must hold the very same poses.
# Needs: EDGETRACKD, EDGETRACK, NETNS_RUN, LCM_TYPES_JAR, LCM_JAR, JAVAC, JAVA, JAVA_SRC.
source "$(dirname "$0")/../apps/lib.sh"
if [ "${EDGETRACK_NETNS:-}" != 1 ]; then
  exec bash "$NETNS_RUN" bash "$0" "$@"
fi
url="udpm://239.255.76.67:7667?ttl=0"

cat >"$tmp/daemon.toml" <<TOML
[daemon]
status_period_s = 0.5
[source]
kind = "sim"
[source.sim]
width = 960
height = 540
fps = 15
frames = 45
motion = "scripted"
distance_m = 0.2
period_s = 3
[[target]]
id = 5
[lcm]
url = "$url"
TOML

# wait_for_file FILE: until lcm-logger has created it (it subscribes before it creates the file).
wait_for_file() {
  local n=0
  while [ ! -e "$1" ] && [ $n -lt 100 ]; do sleep 0.05; n=$((n + 1)); done
}

lcm-logger --lcm-url="$url" -f "$tmp/session.lcmlog" >"$tmp/logger.out" 2>&1 &
logger=$!
wait_for_file "$tmp/session.lcmlog"
"$EDGETRACKD" --config "$tmp/daemon.toml" 2>"$tmp/daemon.err"
daemon_rc=$?
sleep 0.5
kill -INT "$logger"
wait "$logger" 2>/dev/null
[ "$daemon_rc" -eq 0 ] && pass "daemon ran its 45 frames and exited 0" ||
  { fail "daemon exit $daemon_rc"; sed 's/^/     | /' "$tmp/daemon.err" | tail -10; }

expect_exit 0 "edgetrack log2csv reads the log" -- "$EDGETRACK" log2csv "$tmp/session.lcmlog" \
  -o "$tmp/session.csv"
rows=$(($(wc -l <"$tmp/session.csv") - 1))
# How many of the 45 frames show the board is the tracker's business; here it must be some, and
# every decoder below must agree on exactly how many.
[ "$rows" -ge 1 ] && pass "CSV holds $rows poses from 45 frames" || fail "CSV holds no pose"
expect_in "$tmp/session.csv" "log_utime,channel,sequence" "CSV has its header"

# Java side: compile the decoder against the jar this build made, decode the same log.
mkdir -p "$tmp/java"
if "$JAVAC" -nowarn -d "$tmp/java" -cp "$LCM_JAR:$LCM_TYPES_JAR" "$JAVA_SRC" 2>"$tmp/javac.err"; then
  pass "Java decoder compiles against edgetrack-lcmtypes.jar"
else
  fail "javac: $(head -5 "$tmp/javac.err")"
fi
if "$JAVA" -cp "$LCM_JAR:$LCM_TYPES_JAR:$tmp/java" DumpPoses "$tmp/session.lcmlog" EDGETRACK_POSE \
  EDGETRACK_STATUS EDGETRACK_TRUTH >"$tmp/java.csv" 2>"$tmp/java.err"; then
  pass "Java decodes every pose, status and truth message: $(cat "$tmp/java.err")"
else
  fail "Java decoding failed: $(head -5 "$tmp/java.err")"
fi
grep -q "status ([1-9][0-9]* RUNNING), [1-9][0-9]* truth" "$tmp/java.err" &&
  pass "Java saw RUNNING status messages and ground truth" || fail "Java: $(cat "$tmp/java.err")"

# compare_poses A B [SKIP_COLUMNS]: every value of every row equal as doubles (Java prints the
# shortest repr, C++ %.17g; both round-trip exactly); the verdict goes to $tmp/compare.out.
compare_poses() {
  python3 - "$1" "$2" "${3:-}" <<'PY' >"$tmp/compare.out" 2>&1
import csv, sys
a = list(csv.reader(open(sys.argv[1])))
b = list(csv.reader(open(sys.argv[2])))
skip = {int(c) for c in sys.argv[3].split(",") if c}
assert a[0] == b[0], f"headers differ: {a[0]} vs {b[0]}"
assert len(a) == len(b), f"{len(a) - 1} rows vs {len(b) - 1}"
assert len(a) > 1, "no rows"
for i, (ra, rb) in enumerate(zip(a[1:], b[1:]), 1):
    for j, (x, y) in enumerate(zip(ra, rb)):
        if j in skip or x == y:
            continue
        try:
            if float(x) == float(y):
                continue
        except ValueError:
            pass
        raise SystemExit(f"row {i} column {a[0][j]}: {x} vs {y}")
print(f"{len(a) - 1} rows equal")
PY
}
# same_poses A B NAME [SKIP_COLUMNS]
same_poses() {
  if compare_poses "$1" "$2" "${4:-}"; then pass "$3: $(cat "$tmp/compare.out")"; else
    fail "$3: $(cat "$tmp/compare.out")"
  fi
}
same_poses "$tmp/session.csv" "$tmp/java.csv" "Java and C++ decode the same poses, field by field"

# Replay: lcm-logplayer publishes the log again; a second logger subscribes and records it.
lcm-logger --lcm-url="$url" -f "$tmp/replay.lcmlog" >"$tmp/logger2.out" 2>&1 &
logger=$!
wait_for_file "$tmp/replay.lcmlog"
lcm-logplayer --lcm-url="$url" --speed=4 "$tmp/session.lcmlog" >"$tmp/player.out" 2>&1
player_rc=$?
sleep 0.5
kill -INT "$logger"
wait "$logger" 2>/dev/null
[ "$player_rc" -eq 0 ] && pass "lcm-logplayer replays the log" || fail "lcm-logplayer exit $player_rc"
expect_exit 0 "log2csv reads the replayed log" -- "$EDGETRACK" log2csv "$tmp/replay.lcmlog" \
  -o "$tmp/replay.csv"
# Column 0 (log_utime) is when the subscriber received it, so it differs; everything else must not.
same_poses "$tmp/session.csv" "$tmp/replay.csv" "the replay gives the same poses" 0

# Negative controls: log2csv refuses what is not a log, and the comparison notices a change.
printf 'not an lcm log\n' >"$tmp/junk.lcmlog"
expect_exit 65 "log2csv refuses a file that is not an LCM log" -- "$EDGETRACK" log2csv \
  "$tmp/junk.lcmlog"
expect_in "$tmp/err" "not an LCM log" "the refusal says why"
expect_exit 65 "log2csv refuses a missing file" -- "$EDGETRACK" log2csv "$tmp/missing.lcmlog"
sed '3s/,5,1,/,6,1,/' "$tmp/session.csv" >"$tmp/altered.csv"
if ! compare_poses "$tmp/session.csv" "$tmp/altered.csv" 0 && grep -q "target_id" "$tmp/compare.out"; then
  pass "negative control: an altered target_id is caught"
else
  fail "negative control not caught: $(cat "$tmp/compare.out")"
fi
finish
