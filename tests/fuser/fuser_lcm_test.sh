#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# edgetrack-fuser as a program, over real LCM UDP multicast in a private network namespace:
# edgetrackd on its synthetic camera (camera 0) publishes poses, status and ground truth; fuser A
# has identity extrinsics for camera 0 (world = camera frame), fuser B the camera at (1, -0.5, 2)
# turned 90 degrees about x; lcm-logger records everything. Checked from the log: fused targets
# arrive, tracking, within 1 mm and 0.5 degree of the truth in A's world and of the truth moved by
# B's extrinsics in B's; the clock estimate of a camera on this host is a small offset; and after
# edgetrackd is killed (SIGKILL) fuser A's status reports camera 0 dead within 0.5 s. Both fusers
# then stop on SIGTERM with exit 0; a configuration naming a missing extrinsics file exits 78.
# examples/master_loop runs against fuser A for a second meanwhile.
# Needs: EDGETRACKD, EDGETRACK, FUSER, MASTER_LOOP, NETNS_RUN.
source "$(dirname "$0")/../apps/lib.sh"
if [ "${EDGETRACK_NETNS:-}" != 1 ]; then
  exec bash "$NETNS_RUN" bash "$0" "$@"
fi
url="udpm://239.255.76.67:7667?ttl=0"

cat >"$tmp/daemon.toml" <<TOML
[daemon]
camera_id = 0
# Below the fuser's camera_timeout_s, so a camera that sees nothing still counts as alive.
status_period_s = 0.1
[source]
kind = "sim"
[source.sim]
width = 960
height = 540
fps = 15
motion = "scripted"
distance_m = 0.3
depth_amplitude_m = 0.02
max_tilt_deg = 20
max_roll_deg = 30
period_s = 6
[[target]]
id = 7
[lcm]
url = "$url"
TOML

cat >"$tmp/identity.yaml" <<'YAML'
%YAML:1.0
---
camera_id: 0
date: "2026-01-01"
method: "identity"
position_m: [ 0., 0., 0. ]
orientation_wxyz: [ 1., 0., 0., 0. ]
YAML
cat >"$tmp/moved.yaml" <<'YAML'
%YAML:1.0
---
camera_id: 0
date: "2026-01-01"
method: "test: 90 degrees about x, at (1, -0.5, 2)"
position_m: [ 1., -0.5, 2. ]
orientation_wxyz: [ 0.70710678118654752, 0.70710678118654752, 0., 0. ]
YAML
# fuser_config NAME EXTRINSICS SUFFIX: a fuser whose outputs end in SUFFIX.
fuser_config() {
  cat >"$tmp/$1.toml" <<TOML
[fuser]
camera_timeout_s = 0.3
[lcm]
url = "$url"
[output]
fused_channel = "EDGETRACK_FUSED$3"
status_channel = "EDGETRACK_FUSION_STATUS$3"
status_period_s = 0.5
[[camera]]
camera_id = 0
extrinsics = "$2"
TOML
}
fuser_config a identity.yaml ""
fuser_config b moved.yaml "_B"

expect_exit 0 "fuser --check-config accepts the test's configuration" -- "$FUSER" --check-config "$tmp/a.toml"
expect_in "$tmp/out" 'extrinsics = "'"$tmp"'/identity.yaml"' "--check-config prints the resolved extrinsics path"
sed 's/identity.yaml/missing.yaml/' "$tmp/a.toml" >"$tmp/missing.toml"
expect_exit 78 "a missing extrinsics file is refused with exit 78" -- "$FUSER" --config "$tmp/missing.toml"
expect_in "$tmp/err" "missing.yaml" "the refusal names the file"

lcm-logger --lcm-url="$url" -f "$tmp/session.lcmlog" >"$tmp/logger.out" 2>&1 &
logger=$!
n=0
while [ ! -e "$tmp/session.lcmlog" ] && [ $n -lt 100 ]; do sleep 0.05; n=$((n + 1)); done
"$FUSER" --config "$tmp/a.toml" 2>"$tmp/fuser_a.err" &
fuser_a=$!
"$FUSER" --config "$tmp/b.toml" 2>"$tmp/fuser_b.err" &
fuser_b=$!
"$EDGETRACKD" --config "$tmp/daemon.toml" 2>"$tmp/daemon.err" &
daemon=$!
# Until fuser A has published 45 fused targets (the monitor counts them), at most 120 s.
"$EDGETRACK" monitor --json --timeout 120 --url "$url" >"$tmp/monitor.out" 2>&1 &
monitor=$!
waited=0
until [ "$(grep -c '"type":"fused"' "$tmp/monitor.out")" -ge 45 ] || [ $waited -ge 1200 ]; do
  kill -0 "$daemon" 2>/dev/null || break
  sleep 0.1
  waited=$((waited + 1))
done
# The example master loop, on the client library's own LCM thread, predicts target 7 at 1 kHz.
"$MASTER_LOOP" --url "$url" --target 7 --seconds 1 >"$tmp/master.out" 2>&1
master_rc=$?
[ "$master_rc" = 0 ] && grep -q "TRACKING" "$tmp/master.out" &&
  pass "master_loop predicts target 7 at 1 kHz: $(grep summary "$tmp/master.out")" ||
  fail "master_loop (exit $master_rc): $(tail -3 "$tmp/master.out")"
kill_us=$(date +%s%6N)
kill -KILL "$daemon"
wait "$daemon" 2>/dev/null
sleep 1.5
kill -TERM "$monitor" "$fuser_a" "$fuser_b"
wait "$fuser_a"
rc_a=$?
wait "$fuser_b"
rc_b=$?
wait "$monitor" 2>/dev/null
kill -INT "$logger"
wait "$logger" 2>/dev/null
[ "$rc_a" = 0 ] && [ "$rc_b" = 0 ] && pass "both fusers exit 0 on SIGTERM" ||
  { fail "fuser exits on SIGTERM: $rc_a $rc_b"; sed 's/^/     | /' "$tmp/fuser_a.err" | tail -10; }
expect_in "$tmp/fuser_a.err" "running: LCM" "fuser logs that it runs"

for ch in EDGETRACK_TRUTH EDGETRACK_FUSED EDGETRACK_FUSED_B EDGETRACK_FUSION_STATUS; do
  "$EDGETRACK" log2csv "$tmp/session.lcmlog" --channel "$ch" -o "$tmp/$ch.csv" 2>"$tmp/log2csv.err" ||
    fail "log2csv --channel $ch: $(cat "$tmp/log2csv.err")"
done
expect_in "$tmp/EDGETRACK_FUSED.csv" "log_utime,channel,sequence,target_id,state" \
  "log2csv writes fused targets with their header"

python3 - "$tmp" "$kill_us" >"$tmp/check.out" 2>&1 <<'PY'
import csv, math, sys
tmp, kill_us = sys.argv[1], int(sys.argv[2])
def rows(ch):
    with open(f"{tmp}/{ch}.csv") as f:
        return list(csv.DictReader(f))
truth = rows("EDGETRACK_TRUTH")
by_exposure = sorted((int(r["exposure_utime"]), r) for r in truth if r["target_id"] == "7")
def nearest(t):
    best = min(by_exposure, key=lambda e: abs(e[0] - t))
    return best[1] if abs(best[0] - t) < 5000 else None
def quat(r):
    return [float(r[k]) for k in ("qw", "qx", "qy", "qz")]
def qmul(a, b):
    w1, x1, y1, z1 = a; w2, x2, y2, z2 = b
    return [w1*w2 - x1*x2 - y1*y2 - z1*z2, w1*x2 + x1*w2 + y1*z2 - z1*y2,
            w1*y2 - x1*z2 + y1*w2 + z1*x2, w1*z2 + x1*y2 - y1*x2 + z1*w2]
def angle(a, b):
    d = abs(sum(x * y for x, y in zip(a, b)))
    return 2 * math.degrees(math.acos(min(1.0, d)))
def rotate(q, v):
    p = qmul(qmul(q, [0.0] + v), [q[0], -q[1], -q[2], -q[3]])
    return p[1:]
s = math.sqrt(0.5)
extrinsics = {"EDGETRACK_FUSED": ([1, 0, 0, 0], [0, 0, 0]),
              "EDGETRACK_FUSED_B": ([s, s, 0, 0], [1, -0.5, 2])}
failed = 0
for ch, (q_wc, t_wc) in extrinsics.items():
    fused = [r for r in rows(ch) if int(r["flags"]) & 32 == 0 and r["target_id"] == "7"]
    tracking = [r for r in fused if r["state"] == "2"]
    matched = pos = ang = 0.0
    n = 0
    for r in tracking:
        t = nearest(int(r["measurement_utime"]))
        if t is None or r["utime"] != r["measurement_utime"]:
            continue
        p_cam = [float(t[k]) for k in ("x_m", "y_m", "z_m")]
        p_world = [a + b for a, b in zip(rotate(q_wc, p_cam), t_wc)]
        q_world = qmul(q_wc, quat(t))
        e = math.dist(p_world, [float(r[k]) for k in ("x_m", "y_m", "z_m")]) * 1e3
        a = angle(q_world, quat(r))
        pos, ang, n = max(pos, e), max(ang, a), n + 1
    ok = len(tracking) >= 30 and n >= 30 and pos < 1.0 and ang < 0.5
    failed += not ok
    print(f"{'ok  ' if ok else 'FAIL'} {ch}: {len(fused)} fused, {len(tracking)} tracking, "
          f"{n} matched to truth, max error {pos:.4f} mm {ang:.4f} deg (limits 1 mm, 0.5 deg)")
# Negative control: B's targets compared with the truth as the camera saw it (A's world) must fail
# the same check by far, or the comparison above proves nothing about the extrinsics.
b = [r for r in rows("EDGETRACK_FUSED_B") if int(r["flags"]) & 32 == 0 and r["state"] == "2"]
t = nearest(int(b[-1]["measurement_utime"])) if b else None
gap = math.dist([float(t[k]) for k in ("x_m", "y_m", "z_m")],
                [float(b[-1][k]) for k in ("x_m", "y_m", "z_m")]) * 1e3 if t else 0
ok = gap > 100
failed += not ok
print(f"{'ok  ' if ok else 'FAIL'} negative control: B's target is {gap:.0f} mm from the "
      f"untransformed truth (more than 100 mm)")
status = rows("EDGETRACK_FUSION_STATUS")
before = [r for r in status if int(r["log_utime"]) < kill_us]
after = [r for r in status if int(r["log_utime"]) >= kill_us]
alive_before = bool(before) and before[-1]["alive"] == "1" and before[-1]["clock_valid"] == "1"
offset = float(before[-1]["clock_offset_us"]) if before else float("nan")
ok = alive_before and abs(offset) < 20000
failed += not ok
print(f"{'ok  ' if ok else 'FAIL'} camera 0 alive before the kill, clock valid, offset {offset:.0f} us "
      f"(same host: under 20 ms)")
dead = [r for r in after if r["alive"] == "0"]
late = (int(dead[0]["log_utime"]) - kill_us) / 1e3 if dead else float("inf")
ok = bool(dead) and late <= 500
failed += not ok
print(f"{'ok  ' if ok else 'FAIL'} camera 0 reported dead {late:.0f} ms after SIGKILL (limit 500 ms)")
sys.exit(1 if failed else 0)
PY
check_rc=$?
sed 's/^/     /' "$tmp/check.out"
[ "$check_rc" -eq 0 ] && pass "fused targets, world frames and the dead camera checked against the log" ||
  fail "the log's checks (above)"
finish
