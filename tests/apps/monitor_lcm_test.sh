#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# edgetrack monitor against what anyone on the multicast group can send, over real LCM UDP
# multicast inside a private network namespace: the LC03 fragment that crashes liblcm 1.3.1's
# receive thread (the monitor keeps running and counts it as malformed), then spoofed, backwards,
# absurd and stale poses (refused, counted, warned about, kept out of the statistics).
source "$(dirname "$0")/lib.sh"
if [ "${EDGETRACK_NETNS:-}" != 1 ]; then
  exec bash "$NETNS_RUN" bash "$0" "$@"
fi
url="udpm://239.255.76.67:7667?ttl=0"

# start_monitor NAME ARGS...: the monitor in the background (stdout in $tmp/NAME.out, stderr in
# $tmp/NAME.err), returning once its socket is bound to the group's port (7667 is 1DF3).
start_monitor() {
  local name=$1
  shift
  "$EDGETRACK" monitor --url "$url" "$@" >"$tmp/$name.out" 2>"$tmp/$name.err" &
  monitor=$!
  local waited=0
  until grep -qi ":1DF3 " /proc/net/udp || [ $waited -ge 100 ]; do sleep 0.1; waited=$((waited + 1)); done
}
summary_field() { python3 -c 'import json,sys
for line in open(sys.argv[1]):
    d = json.loads(line)
    if d.get("type") == "summary": print(d[sys.argv[2]])' "$tmp/monitor.out" "$1"; }

start_monitor monitor --json --quiet --timeout 3
python3 "$(dirname "$0")/lcm_spoof.py" 239.255.76.67 7667 crash
wait "$monitor"
rc=$?
[ "$rc" -eq 0 ] && pass "monitor survives the 547-byte wrapping fragment (exit 0)" ||
  fail "monitor exit $rc after the wrapping fragment: $(tail -3 "$tmp/monitor.err")"
[ "$(summary_field malformed_datagrams)" = 1 ] && pass "the fragment is counted as malformed" ||
  fail "malformed_datagrams: '$(summary_field malformed_datagrams)'"
[ "$(summary_field poses)" = 3 ] && pass "poses after it are still received" ||
  fail "poses after the fragment: '$(summary_field poses)'"

start_monitor monitor --json --quiet --timeout 3
python3 "$(dirname "$0")/lcm_spoof.py" 239.255.76.67 7667 poses
wait "$monitor"
rc=$?
[ "$rc" -eq 0 ] && pass "monitor exits 0 after the spoofed poses" || fail "monitor exit $rc"
for want in "poses 13" "implausible 2" "backwards 2" "other_source 1" "stale 1" "lost 19"; do
  set -- $want
  got=$(summary_field "$1")
  [ "$got" = "$2" ] && pass "summary $1 = $2" || fail "summary $1 = '$got', wanted $2"
done
expect_in "$tmp/monitor.err" "behind the camera" "z = -5 m is refused with the reason"
expect_in "$tmp/monitor.err" "farther than 100 m" "z = 1e300 m is refused with the reason"
expect_in "$tmp/monitor.err" "sequence went back from 10 to 5" "a backwards sequence is warned about"
expect_in "$tmp/monitor.err" "two publishers use camera id 3" "a second source is warned about"
expect_in "$tmp/monitor.err" "pose #34 published" "a publish clock going back is warned about"
expect_in "$tmp/monitor.err" "stale" "a stale exposure is warned about"
python3 - "$tmp/monitor.out" <<'PY' && pass "per-camera counts in --json" || fail "per-camera counts"
import json, sys
s = [json.loads(l) for l in open(sys.argv[1]) if '"summary"' in l][0]
cams = {(c["camera_id"], c["target_id"]): c for c in s["cameras"]}
assert cams[(3, 7)]["accepted"] == 11 and cams[(3, 7)]["other_source"] == 1, cams
assert cams[(4, 7)]["accepted"] == 2, cams
PY

# Text mode names each camera, and its summary carries the same counts.
start_monitor text --timeout 3
python3 "$(dirname "$0")/lcm_spoof.py" 239.255.76.67 7667 poses
wait "$monitor"
expect_in "$tmp/text.out" "pose    camera 3 #1 " "pose lines name the camera"
expect_in "$tmp/text.out" "refused 2 implausible, 2 backwards, 1 from a second source, 1 stale" \
  "the text summary counts what was refused"
finish
