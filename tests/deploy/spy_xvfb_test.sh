#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# lcm-spy decodes edgetrack's channels out of the box: edgetrackd publishes over udpm inside a
# private network namespace, `edgetrack spy` starts lcm-spy under Xvfb in the same namespace, and
# a Java agent inside lcm-spy's JVM (java/SpyProbe.java) reads lcm-spy's own channel table (the
# type it matched by fingerprint, messages, undecodable count) and the message it decoded last,
# double-clicks the pose channel to open the structure viewer, and keeps screenshots in
# ARTIFACT_DIR. Negative control: the same run with a jar that lacks our types must show lcm-spy's
# "?? <fingerprint>" instead of a type.
# Needs: EDGETRACKD, EDGETRACK, NETNS_RUN, JAVAC, LCM_JAR, JAVA_SRC_DIR, ARTIFACT_DIR.
source "$(dirname "$0")/../apps/lib.sh"
if ! command -v Xvfb >/dev/null; then
  echo "SKIP: Xvfb missing (apt install xvfb; tools/install-deps.sh does)"
  exit 77
fi
if [ "${EDGETRACK_NETNS:-}" != 1 ]; then
  exec bash "$NETNS_RUN" bash "$0" "$@"
fi
mkdir -p "$ARTIFACT_DIR"

# The agent jar.
mkdir -p "$tmp/probe"
if ! "$JAVAC" -nowarn -d "$tmp/probe" "$JAVA_SRC_DIR/SpyProbe.java" >"$tmp/javac.out" 2>&1; then
  fail "javac SpyProbe.java: $(cat "$tmp/javac.out")"
  finish
  exit
fi
printf 'Premain-Class: SpyProbe\n' >"$tmp/manifest"
"$(dirname "$JAVAC")/jar" cfm "$tmp/probe.jar" "$tmp/manifest" -C "$tmp/probe" . || fail "jar"

# Xvfb picks a free display itself (-displayfd): the X socket directory is shared with the host.
Xvfb -displayfd 3 -screen 0 1024x768x24 -nolisten tcp 3>"$tmp/display" 2>"$tmp/xvfb.err" &
xvfb=$!
n=0
while [ ! -s "$tmp/display" ] && [ $n -lt 100 ]; do sleep 0.1; n=$((n + 1)); done
display=:$(head -1 "$tmp/display")
[ -s "$tmp/display" ] && pass "Xvfb on display $display" || fail "Xvfb did not start: $(cat "$tmp/xvfb.err")"

cat >"$tmp/daemon.toml" <<'TOML'
[daemon]
status_period_s = 0.5
[source]
kind = "sim"
[source.sim]
width = 640
height = 480
fps = 15
motion = "static"
distance_m = 0.3
[[target]]
id = 5
square_size_m = 0.01
TOML
"$EDGETRACKD" --config "$tmp/daemon.toml" 2>"$tmp/daemon.err" &
daemon=$!

# run_spy OUT_DIR [ENV...]: `edgetrack spy` with the probe; its output in OUT_DIR/spy.out.
run_spy() {
  local out=$1
  shift
  mkdir -p "$out"
  env "$@" DISPLAY="$display" \
    JAVA_TOOL_OPTIONS="-javaagent:$tmp/probe.jar=$out,60,5,EDGETRACK_POSE,EDGETRACK_POSE,EDGETRACK_STATUS,EDGETRACK_TRUTH" \
    timeout 120 "$EDGETRACK" spy >"$out/spy.out" 2>&1
}

run_spy "$tmp/spy"
rc=$?
[ $rc -eq 0 ] && pass "edgetrack spy ran under Xvfb and saw all three channels (exit 0)" ||
  { fail "edgetrack spy: exit $rc"; sed 's/^/     | /' "$tmp/spy/spy.out" | tail -20; }
grep '^spy-row\|^Found' "$tmp/spy/spy.out" | sed 's/^/     | /'
for pair in EDGETRACK_POSE:lcmt_pose EDGETRACK_STATUS:lcmt_status EDGETRACK_TRUTH:lcmt_truth; do
  ch=${pair%%:*} type=${pair#*:}
  if awk -v ch="$ch" -v ty="$type" '$1 == "spy-row" && $2 == ch && $3 == ty && $4 > 0 && $5 == 0 {ok = 1}
      END {exit !ok}' "$tmp/spy/spy.out"; then
    pass "lcm-spy decodes $ch as $type (messages > 0, undecodable 0)"
  else
    fail "lcm-spy's row for $ch: $(grep "^spy-row $ch " "$tmp/spy/spy.out")"
  fi
done
# The pose lcm-spy decoded is the one the daemon published: target 5, 0.3 m in front.
last=$(grep '^spy-last EDGETRACK_POSE ' "$tmp/spy/spy.out")
echo "     | ${last:0:300}"
if python3 - "$last" <<'PY'
import re, sys
line = sys.argv[1]
assert " edgetrack.lcmt_pose " in line, line
assert re.search(r" target_id=5( |$)", line), "target_id"
z = float(re.search(r" position_m=\[[^;]*;[^;]*;([^;\]]*)\]", line).group(1))
assert abs(z - 0.3) < 0.005, f"z {z}"
PY
then pass "lcm-spy's last decoded pose: edgetrack.lcmt_pose, target 5, z 0.3 m"; else
  fail "lcm-spy's last decoded pose is not the daemon's"
fi
grep -q '^spy-window EDGETRACK_POSE$' "$tmp/spy/spy.out" &&
  pass "a double click opened lcm-spy's structure viewer for EDGETRACK_POSE" ||
  fail "no viewer window for EDGETRACK_POSE: $(grep '^spy-window' "$tmp/spy/spy.out" | tr '\n' ' ')"
for png in lcm-spy.png lcm-spy-viewer.png; do
  # Debian's python3 (python3-pil), not whatever python3 comes first on PATH.
  if /usr/bin/python3 -c "
import sys
from PIL import Image
im = Image.open(sys.argv[1]).convert('RGB')
colours = im.getcolors(1 << 24)
print(f'{im.size[0]}x{im.size[1]}, {len(colours)} colours')
sys.exit(0 if im.size == (1024, 768) and len(colours) > 16 else 1)" "$tmp/spy/$png" >"$tmp/png.out" 2>&1; then
    cp "$tmp/spy/$png" "$ARTIFACT_DIR/$png"
    pass "screenshot $ARTIFACT_DIR/$png ($(tail -1 "$tmp/png.out"))"
  else
    fail "screenshot $png missing or blank: $(tail -1 "$tmp/png.out")"
  fi
done

# Negative control: a jar without edgetrack's types (lcm.jar itself) in its place.
run_spy "$tmp/control" EDGETRACK_LCMTYPES_JAR="$LCM_JAR"
grep -q '^spy-row EDGETRACK_POSE ?? ' "$tmp/control/spy.out" &&
  pass "negative control: without our jar lcm-spy shows EDGETRACK_POSE as '?? <fingerprint>'" ||
  fail "negative control: $(grep '^spy-row EDGETRACK_POSE' "$tmp/control/spy.out" || tail -5 "$tmp/control/spy.out")"

kill -TERM "$daemon" 2>/dev/null
wait "$daemon" 2>/dev/null
kill -TERM "$xvfb" 2>/dev/null
wait "$xvfb" 2>/dev/null
finish
