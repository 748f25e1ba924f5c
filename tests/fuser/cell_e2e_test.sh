#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The synthetic 3-camera cell on simulated hosts (tools/netns-cell.sh): three edgetrackd, one per
# edge host, on config/cell/camera0.toml, camera1.toml (its clock 50 ms ahead) and
# camera2-hidden.toml (the board hidden from it 3 s of every 12), and edgetrack-fuser with
# config/cell/fuser.toml on the master host, all over LCM multicast across the cell's bridge;
# lcm-logger on the master records everything. Checked from the log: fused targets in the world
# frame close to the world truth (and each camera's own error, for comparison), the fused target
# going on while camera 2 cannot see the board, all three cameras alive with their clock offsets
# estimated near the injected ones; then camera 2's daemon is killed (SIGKILL): fused targets go
# on and the fusion status reports camera 2 dead within 0.5 s.
# Needs: EDGETRACKD, EDGETRACK, FUSER, NETNS_CELL, CELL_CONFIG (config/cell). Optional:
# CELL_SECONDS (steady-state seconds before the kill, default 14), CELL_KEEP (a folder: the log,
# CSVs and the figures are copied there).
source "$(dirname "$0")/../apps/lib.sh"
if [ -z "${CELL_DIR:-}" ]; then
  exec bash "$NETNS_CELL" --edges 3 bash "$0" "$@"
fi
seconds=${CELL_SECONDS:-14}
url="udpm://239.255.76.67:7667?ttl=1"
configs=(camera0.toml camera1.toml camera2-hidden.toml)

$CELL_EXEC master lcm-logger --lcm-url="$url" -f "$tmp/session.lcmlog" >"$tmp/logger.out" 2>&1 &
logger=$!
n=0
while [ ! -e "$tmp/session.lcmlog" ] && [ $n -lt 100 ]; do sleep 0.05; n=$((n + 1)); done
$CELL_EXEC master "$FUSER" --config "$CELL_CONFIG/fuser.toml" 2>"$tmp/fuser.err" &
fuser=$!
daemons=()
for i in 0 1 2; do
  $CELL_EXEC "edge$i" "$EDGETRACKD" --config "$CELL_CONFIG/${configs[$i]}" 2>"$tmp/daemon$i.err" &
  daemons+=($!)
done
# The monitor on the master counts fused targets: wait for the first, at most 60 s.
$CELL_EXEC master "$EDGETRACK" monitor --json --timeout 120 --url "$url" \
  --pose-channel EDGETRACK_POSE_CAM0 --status-channel EDGETRACK_STATUS_CAM0 \
  --truth-channel EDGETRACK_TRUTH_CAM0 >"$tmp/monitor.out" 2>&1 &
monitor=$!
waited=0
until grep -q '"type":"fused"' "$tmp/monitor.out" || [ $waited -ge 600 ]; do
  sleep 0.1
  waited=$((waited + 1))
done
start_us=$(date +%s%6N)
sleep "$seconds"
alive=0
for p in "${daemons[@]}"; do kill -0 "$p" 2>/dev/null && alive=$((alive + 1)); done
[ "$alive" = 3 ] && pass "three daemons on three hosts running after ${seconds} s" ||
  fail "only $alive of 3 daemons running"
kill_us=$(date +%s%6N)
kill -KILL "${daemons[2]}"
wait "${daemons[2]}" 2>/dev/null
sleep 2
end_us=$(date +%s%6N)
kill -TERM "${daemons[0]}" "${daemons[1]}" "$fuser" "$monitor" 2>/dev/null
wait "$fuser"
rc=$?
[ "$rc" = 0 ] && pass "fuser exits 0 on SIGTERM" || fail "fuser exit $rc: $(tail -3 "$tmp/fuser.err")"
wait "${daemons[0]}" "${daemons[1]}" "$monitor" 2>/dev/null
kill -INT "$logger"
wait "$logger" 2>/dev/null

for ch in EDGETRACK_FUSED EDGETRACK_FUSION_STATUS EDGETRACK_WORLD_TRUTH_CAM0 \
  EDGETRACK_POSE_CAM0 EDGETRACK_POSE_CAM1 EDGETRACK_POSE_CAM2 \
  EDGETRACK_TRUTH_CAM0 EDGETRACK_TRUTH_CAM1 EDGETRACK_TRUTH_CAM2; do
  "$EDGETRACK" log2csv "$tmp/session.lcmlog" --channel "$ch" -o "$tmp/$ch.csv" 2>"$tmp/log2csv.err" ||
    fail "log2csv --channel $ch: $(cat "$tmp/log2csv.err")"
done

python3 - "$tmp" "$start_us" "$kill_us" "$end_us" >"$tmp/check.out" 2>&1 <<'PY'
import csv, math, sys
tmp, start_us, kill_us, end_us = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
def rows(ch):
    with open(f"{tmp}/{ch}.csv") as f:
        return list(csv.DictReader(f))
def vec(r, keys=("x_m", "y_m", "z_m")):
    return [float(r[k]) for k in keys]
def quat(r):
    return vec(r, ("qw", "qx", "qy", "qz"))
def angle(a, b):
    d = abs(sum(x * y for x, y in zip(a, b)))
    return 2 * math.degrees(math.acos(min(1.0, d)))
def stats(errors):
    if not errors:
        return 0, float("nan"), float("nan"), float("nan")
    s = sorted(errors)
    return (len(s), math.sqrt(sum(e * e for e in s) / len(s)), s[len(s) // 2], s[-1])
failed = 0
def check(ok, text):
    global failed
    failed += not ok
    print(f"{'ok  ' if ok else 'FAIL'} {text}")

# World truth from camera 0 (its host's clock is the master's: offset 0 on one machine). Every
# camera exposes on the same grid of the clock, so a measurement of any camera falls on one of
# its instants.
truth = {}
for r in rows("EDGETRACK_WORLD_TRUTH_CAM0"):
    if r["target_id"] == "1":
        truth[int(r["exposure_utime"])] = r
times = sorted(truth)
def nearest(t):
    import bisect
    i = bisect.bisect_left(times, t)
    best = min((times[j] for j in (i - 1, i) if 0 <= j < len(times)), key=lambda x: abs(x - t),
               default=None)
    return truth[best] if best is not None and abs(best - t) < 5000 else None

fused = [r for r in rows("EDGETRACK_FUSED") if int(r["flags"]) & 32 == 0 and r["target_id"] == "1"]
steady = [r for r in fused if r["state"] == "2" and start_us <= int(r["log_utime"]) < kill_us]
pos, ang = [], []
per_camera = {}
for r in steady:
    if r["utime"] != r["measurement_utime"]:
        continue
    t = nearest(int(r["measurement_utime"]))
    if t is None:
        continue
    e = math.dist(vec(t), vec(r)) * 1e3
    pos.append(e)
    ang.append(angle(quat(t), quat(r)))
    per_camera.setdefault(r["measurement_camera_id"], []).append(e)
n, rms, p50, mx = stats(pos)
amax = max(ang) if ang else float("nan")
check(n >= 100 and mx < 2.0 and amax < 0.5,
      f"fused (world frame) vs world truth: {n} states at their measurement, position rms "
      f"{rms:.4f} mm p50 {p50:.4f} mm max {mx:.4f} mm, angle max {amax:.4f} deg "
      f"(limits: >= 100 states, 2 mm, 0.5 deg)")
cams = sorted(per_camera)
check(cams == ["0", "1", "2"], f"fused states updated by cameras {cams} (want 0, 1, 2)")

# Each camera alone, in its own frame against its own truth (a rigid map with the exact
# extrinsics keeps distances: the same error in the world).
for cam in "012":
    truth_c = {(r["sequence"], r["target_id"]): r for r in rows(f"EDGETRACK_TRUTH_CAM{cam}")}
    errs, angs = [], []
    for r in rows(f"EDGETRACK_POSE_CAM{cam}"):
        t = truth_c.get((r["sequence"], r["target_id"]))
        if t is not None and int(r["log_utime"]) >= start_us:
            errs.append(math.dist(vec(t), vec(r)) * 1e3)
            angs.append(angle(quat(t), quat(r)))
    n, rms, p50, mx = stats(errs)
    print(f"     camera {cam} alone (camera frame vs truth): {n} poses, position rms {rms:.4f} mm "
          f"p50 {p50:.4f} mm max {mx:.4f} mm, angle max {max(angs, default=float('nan')):.4f} deg")

# The hidden stretch: camera 2 publishes no pose exposed in [3, 6) s of the 12 s loop, and the
# fused target stays tracking meanwhile, on cameras 0 and 1.
cam2 = [int(r["exposure_utime"]) for r in rows("EDGETRACK_POSE_CAM2")]
in_hidden = [t for t in cam2 if 3.0 <= (t * 1e-6) % 12.0 < 6.0]
check(not in_hidden, f"camera 2 posed no frame of its hidden stretch ({len(in_hidden)} did; "
      f"{len(cam2)} poses in all)")
# From the first tracking state on: a start that falls in the hidden stretch acquires there.
first_tracking = min((int(r["log_utime"]) for r in fused if r["state"] == "2"), default=kill_us)
hidden_fused = [r for r in fused if 3.2 <= (int(r["measurement_utime"]) * 1e-6) % 12.0 < 5.8
                and first_tracking <= int(r["log_utime"]) < kill_us]
hidden_states = {r["state"] for r in hidden_fused}
hidden_cams = {r["measurement_camera_id"] for r in hidden_fused}
check(len(hidden_fused) >= 10 and hidden_states == {"2"} and "2" not in hidden_cams,
      f"while hidden from camera 2: {len(hidden_fused)} fused states, states {sorted(hidden_states)}, "
      f"from cameras {sorted(hidden_cams)} (want tracking, from 0 and 1 only)")

status = rows("EDGETRACK_FUSION_STATUS")
before = {}
for r in status:
    if int(r["log_utime"]) < kill_us:
        before[r["camera_id"]] = r
alive = all(before.get(c, {}).get("alive") == "1" and before[c]["clock_valid"] == "1"
            for c in "012")
check(alive, "cameras 0, 1 and 2 alive before the kill, clocks valid")
off = {c: float(before[c]["clock_offset_us"]) for c in before}
unc = {c: float(before[c]["clock_uncertainty_us"]) for c in before}
# master = host + offset: camera 1's stamps run 50 ms ahead, so its offset is -50 ms plus the
# path's minimum delay, which the other cameras' offsets show on their own.
rel = off.get("1", float("nan")) - (off.get("0", float("nan")) + off.get("2", float("nan"))) / 2
check(abs(rel + 50000) < 200 and abs(off.get("1", 0) + 50000) < 1000,
      f"clock offsets (master - host): camera 0 {off.get('0', float('nan')):.1f} us, camera 1 "
      f"{off.get('1', float('nan')):.1f} us, camera 2 {off.get('2', float('nan')):.1f} us "
      f"(uncertainty {unc.get('0', 0):.1f}/{unc.get('1', 0):.1f}/{unc.get('2', 0):.1f} us); camera 1 "
      f"against the others {rel:.1f} us, injected -50000 us (limit 200 us)")
dead = [r for r in status if int(r["log_utime"]) >= kill_us and r["camera_id"] == "2"
        and r["alive"] == "0"]
late = (int(dead[0]["log_utime"]) - kill_us) / 1e3 if dead else float("inf")
check(late <= 500, f"camera 2 reported dead {late:.0f} ms after SIGKILL (limit 500 ms)")
others = [r for r in status if int(r["log_utime"]) >= kill_us + 600000 and r["camera_id"] in "01"]
check(bool(others) and all(r["alive"] == "1" for r in others),
      "cameras 0 and 1 still alive after the kill")
after = [r for r in fused if int(r["log_utime"]) >= kill_us + 500000 and r["state"] == "2"]
after_cams = sorted({r["measurement_camera_id"] for r in after})
check(len(after) >= 10 and after_cams == ["0", "1"],
      f"fused output goes on after the kill: {len(after)} tracking states from cameras {after_cams}")
sys.exit(1 if failed else 0)
PY
check_rc=$?
sed 's/^/     /' "$tmp/check.out"
[ "$check_rc" -eq 0 ] && pass "the cell's fused targets, clocks and dead camera checked against the log" ||
  fail "the log's checks (above)"
if [ -n "${CELL_KEEP:-}" ]; then
  mkdir -p "$CELL_KEEP" && cp "$tmp"/*.csv "$tmp"/*.err "$tmp/check.out" "$tmp/session.lcmlog" "$CELL_KEEP/"
fi
for i in 0 1 2; do
  grep -qi "error" "$tmp/daemon$i.err" && { echo "     daemon $i's log:"; tail -5 "$tmp/daemon$i.err" | sed 's/^/     | /'; }
done
finish
