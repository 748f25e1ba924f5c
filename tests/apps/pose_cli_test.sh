#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# edgetrack render -> edgetrack pose: poses of rendered frames match their ground truth, and
# unreadable or non-image inputs give a clear error and a non-zero exit, never a crash.
source "$(dirname "$0")/lib.sh"

# Three frames of the board on a static pose and three on the scripted path, facing within 30 deg.
cat >"$tmp/static.toml" <<'TOML'
[source]
kind = "sim"
[source.sim]
motion = "static"
distance_m = 0.3
roll_deg = 160
pitch_deg = 20
yaw_deg = -15
offset_x_m = 0.01
[[target]]
id = 1
TOML
expect_exit 0 "render static frames" -- "$EDGETRACK" render --config "$tmp/static.toml" --out "$tmp/static" --count 2
expect_exit 0 "render scripted frames" -- "$EDGETRACK" render --out "$tmp/scripted" --count 3
for set in static scripted; do
  expect_exit 0 "pose on rendered $set frames" -- "$EDGETRACK" pose --camera "$tmp/$set/camera.yaml" \
    --board 9x6:0.005 "$tmp/$set"/frame_*.png
  cp "$tmp/out" "$tmp/$set.jsonl"
  # Compare with the ground truth, frame by frame.
  if python3 - "$tmp/$set.jsonl" "$tmp/$set/truth.jsonl" >"$tmp/cmp" 2>&1 <<'PY'
import json, math, sys, os
poses = [json.loads(l) for l in open(sys.argv[1])]
truth = {t["image"]: t for t in map(json.loads, open(sys.argv[2]))}
assert poses, "no output"
worst_p = worst_a = 0.0
for p in poses:
    t = truth[os.path.basename(p["image"])]["targets"][0]
    assert p["found"], p
    dp = math.dist(p["position_m"], t["position_m"]) * 1e3
    dot = abs(sum(a * b for a, b in zip(p["orientation_wxyz"], t["orientation_wxyz"])))
    da = math.degrees(2 * math.acos(min(1.0, dot)))
    worst_p, worst_a = max(worst_p, dp), max(worst_a, da)
print(f"max position error {worst_p:.4f} mm, max angle error {worst_a:.4f} deg")
sys.exit(0 if worst_p <= 0.5 and worst_a <= 0.1 else 1)
PY
  then pass "$set poses match ground truth: $(cat "$tmp/cmp")"; else fail "$set poses: $(cat "$tmp/cmp")"; fi
done

# Without --board, stderr says which board is looked for; with --board, it does not.
expect_exit 0 "pose without --board" -- "$EDGETRACK" pose --camera "$tmp/static/camera.yaml" \
  "$tmp/static/frame_000000.png"
expect_in "$tmp/err" "no --board given: looking for 9x6 inner corners of 5 mm squares" \
  "pose names the board it assumes"
"$EDGETRACK" pose --camera "$tmp/static/camera.yaml" --board 9x6:0.005 \
  "$tmp/static/frame_000000.png" >/dev/null 2>"$tmp/err"
if grep -q "no --board" "$tmp/err"; then fail "pose with --board still says it assumes one"; else
  pass "pose with --board assumes nothing"; fi

# Bad inputs. Exit 65 (EX_DATAERR) with a message, and a JSON line saying found=false.
printf 'not an image\n' >"$tmp/text.png"
: >"$tmp/empty.png"
head -c 2000 "$tmp/static/frame_000000.png" >"$tmp/truncated.png"
mkdir -p "$tmp/adir"
for bad in text.png empty.png truncated.png adir nonexistent.png; do
  expect_exit 65 "pose refuses $bad" -- "$EDGETRACK" pose --camera "$tmp/static/camera.yaml" "$tmp/$bad"
  expect_in "$tmp/err" "$bad" "the message names $bad"
  expect_in "$tmp/out" '"found":false' "$bad still gets a JSON line"
done
# One bad image among good ones: every image gets its line, the exit says something failed.
expect_exit 65 "a bad image among good ones" -- "$EDGETRACK" pose --camera "$tmp/static/camera.yaml" \
  "$tmp/static/frame_000000.png" "$tmp/text.png" "$tmp/static/frame_000001.png"
[ "$(grep -c '"found":true' "$tmp/out")" -eq 2 ] && pass "the good images still get their poses" ||
  fail "good images lost: $(cat "$tmp/out")"
# A picture of the wrong size for the calibration is refused, not posed.
python3 -c "import sys; sys.stdout.buffer.write(b'P5\n640 480\n255\n' + bytes(640*480))" >"$tmp/small.pgm"
expect_exit 65 "wrong image size refused" -- "$EDGETRACK" pose --camera "$tmp/static/camera.yaml" "$tmp/small.pgm"
expect_in "$tmp/err" "calibration is for 1920x1080" "size mismatch explained"
# An image with no board: found false, and that is not an error.
python3 -c "import sys; sys.stdout.buffer.write(b'P5\n1920 1080\n255\n' + bytes([128])*(1920*1080))" >"$tmp/grey.pgm"
expect_exit 0 "an image without a board" -- "$EDGETRACK" pose --camera "$tmp/static/camera.yaml" "$tmp/grey.pgm"
expect_in "$tmp/out" '"found":false' "no board is found=false"
# Bad camera files and boards.
expect_exit 78 "missing camera file" -- "$EDGETRACK" pose --camera "$tmp/nope.yaml" "$tmp/grey.pgm"
expect_in "$tmp/err" "nope.yaml" "missing camera file named"
expect_exit 78 "camera file that is not YAML" -- "$EDGETRACK" pose --camera "$tmp/text.png" "$tmp/grey.pgm"
expect_exit 64 "symmetric board refused" -- "$EDGETRACK" pose --camera "$tmp/static/camera.yaml" --board 8x6:0.005 "$tmp/grey.pgm"
expect_in "$tmp/err" "180" "symmetric board explained"
expect_exit 64 "zero square size refused" -- "$EDGETRACK" pose --camera "$tmp/static/camera.yaml" --board 9x6:0 "$tmp/grey.pgm"
# A tag id is range-checked before it is narrowed, and an empty one is not tag 0.
for spec in tag36h11:4294967296:0.05 tag36h11::0.05 tag36h11:-1:0.05 tag36h11:+3:0.05 tag36h11:587:0.05; do
  expect_exit 64 "--tag $spec refused" -- "$EDGETRACK" pose --camera "$tmp/static/camera.yaml" --tag "$spec" "$tmp/grey.pgm"
  expect_in "$tmp/err" "--tag $spec" "--tag $spec named"
done
expect_exit 0 "--tag tag36h11:586:0.05 accepted" -- "$EDGETRACK" pose --camera "$tmp/static/camera.yaml" \
  --tag tag36h11:586:0.05 "$tmp/grey.pgm"
finish
