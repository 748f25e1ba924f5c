#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# AprilTags and tagged objects through the programs, as a user meets them: print a cube's sheet,
# render a board, a tag and the tagged cube in one frame, pose every target of the configuration
# from the pictures against the ground truth, and have the daemon publish them over LCM (in a
# private network namespace) to a monitor that checks them. Bad input is refused with its code.
source "$(dirname "$0")/lib.sh"
if [ "${EDGETRACK_NETNS:-}" != 1 ]; then
  exec bash "$NETNS_RUN" bash "$0" "$@"
fi
objects="$(cd "$(dirname "$0")/../../presets/objects" && pwd)"

# --- print-tags -----------------------------------------------------------------------------
expect_exit 0 "print the cube's sheet" -- "$EDGETRACK" print-tags --layout "$objects/cube50.toml" \
  -o "$tmp/cube50.svg"
faces=$(grep -c '<g id="tag-' "$tmp/cube50.svg" || true)
if [ "$faces" = 6 ]; then pass "the sheet has the cube's six faces"; else
  fail "the sheet has $faces faces, not 6"
fi
expect_in "$tmp/cube50.svg" 'width="210mm"' "the sheet is an A4 page in millimetres"
expect_exit 0 "print a range of tags" -- "$EDGETRACK" print-tags --family tag25h9 --ids 0-3 \
  --size-mm 30 -o "$tmp/range.svg"
expect_exit 64 "an id outside the family is refused" -- "$EDGETRACK" print-tags --family tag16h5 \
  --ids 0-30 -o "$tmp/bad.svg"
expect_exit 64 "print-tags without tags is refused" -- "$EDGETRACK" print-tags -o "$tmp/none.svg"
printf 'name = "x"\n[cube]\nedge_m = 0.05\n' >"$tmp/bad_layout.toml"
expect_exit 78 "a bad layout is refused" -- "$EDGETRACK" print-tags --layout "$tmp/bad_layout.toml" \
  -o "$tmp/bad.svg"
expect_in "$tmp/err" "bad_layout.toml:2" "the message names the layout's line"

# --- one scene: a board, a tag and the cube -------------------------------------------------
cp "$objects/cube50.toml" "$tmp/cube50.toml"
cat >"$tmp/scene.toml" <<'TOML'
[daemon]
status_period_s = 0.5
[source]
kind = "sim"
[source.sim]
fps = 10
motion = "static"
distance_m = 0.5
pitch_deg = 20
yaw_deg = -25
roll_deg = 10
frames = 30
[[target]]
id = 1
inner_corners = [9, 6]
square_size_m = 0.01
sim_offset_m = [-0.15, -0.06, 0.0]
[[target]]
id = 2
kind = "apriltag"
tag_id = 7
size_m = 0.05
sim_offset_m = [0.15, -0.06, 0.0]
[[target]]
id = 3
kind = "tag_bundle"
layout = "cube50.toml"
sim_offset_m = [0.0, 0.08, 0.0]
[lcm]
url = "udpm://239.255.76.67:7667?ttl=0"
TOML
expect_exit 0 "the scene's configuration is valid" -- "$EDGETRACKD" --check-config "$tmp/scene.toml"
expect_in "$tmp/out" 'kind = "tag_bundle"' "the effective configuration lists the object"
expect_exit 0 "render the scene" -- "$EDGETRACK" render --config "$tmp/scene.toml" \
  --out "$tmp/frames" --count 2
expect_exit 0 "pose every target in the pictures" -- "$EDGETRACK" pose --config "$tmp/scene.toml" \
  "$tmp/frames"/*.png
# Each target of each picture against its ground truth.
if python3 - "$tmp/out" "$tmp/frames/truth.jsonl" >"$tmp/compare.out" 2>&1 <<'PY'; then
import json, math, sys
poses = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
truth = [json.loads(l) for l in open(sys.argv[2]) if l.strip()]
assert len(poses) == 3 * len(truth), f"{len(poses)} lines for {len(truth)} frames of 3 targets"
for frame, t in enumerate(truth):
    want = {x["target_id"]: x for x in t["targets"]}
    for p in poses[3 * frame:3 * frame + 3]:
        tid = p["target_id"]
        assert p["found"], f"frame {frame}: target {tid} not found"
        w = want[tid]
        dp = math.dist(p["position_m"], w["position_m"]) * 1000
        q, r = p["orientation_wxyz"], w["orientation_wxyz"]
        dot = min(1.0, abs(sum(a * b for a, b in zip(q, r))))
        da = math.degrees(2 * math.acos(dot))
        assert dp < 0.5 and da < 0.2, f"frame {frame} target {tid}: {dp:.3f} mm {da:.3f} deg"
        if p["kind"] == "tag_bundle":
            assert len(p["tag_ids"]) >= 2, f"the cube used tags {p['tag_ids']}"
        if p["kind"] == "apriltag":
            assert p["tag_ids"] == [7], p["tag_ids"]
        print(f"frame {frame} target {tid} {p['kind']}: {dp:.4f} mm {da:.4f} deg tags {p.get('tag_ids')}")
PY
  pass "every target posed within 0.5 mm and 0.2 deg: $(tr '\n' ';' <"$tmp/compare.out")"
else
  fail "poses against truth: $(cat "$tmp/compare.out")"
fi
expect_exit 0 "pose --tag on the pictures" -- "$EDGETRACK" pose --camera "$tmp/frames/camera.yaml" \
  --tag tag36h11:7:0.05 "$tmp/frames/frame_000000.png"
expect_in "$tmp/out" '"found":true' "the tag is found with --tag"
expect_exit 64 "a malformed --tag is refused" -- "$EDGETRACK" pose --camera \
  "$tmp/frames/camera.yaml" --tag tag36h11:7 "$tmp/frames/frame_000000.png"

# --- bad tag configurations -----------------------------------------------------------------
sed 's/^tag_id = 7$/tag_id = 9999/' "$tmp/scene.toml" >"$tmp/bad_id.toml"
expect_exit 78 "a tag id outside its family is refused" -- "$EDGETRACKD" --check-config "$tmp/bad_id.toml"
expect_in "$tmp/err" "target[1].tag_id" "the message names the key"
sed 's/^layout = "cube50.toml"$/layout = "missing.toml"/' "$tmp/scene.toml" >"$tmp/bad_layout_cfg.toml"
expect_exit 78 "a missing layout file is refused" -- "$EDGETRACKD" --check-config "$tmp/bad_layout_cfg.toml"

# --- the daemon publishes all three kinds over LCM --------------------------------------------
sed -e 's/^frames = 30$/frames = 0/' "$tmp/scene.toml" >"$tmp/live.toml"
"$EDGETRACKD" --config "$tmp/live.toml" 2>"$tmp/daemon.err" &
daemon=$!
"$EDGETRACK" monitor --json --timeout 120 --min-poses 30 --check-position-mm 0.5 \
  --check-angle-deg 0.2 >"$tmp/monitor.out" 2>"$tmp/monitor.err"
monitor_rc=$?
kill -TERM "$daemon" 2>/dev/null
wait "$daemon"
daemon_rc=$?
if [ "$monitor_rc" = 0 ]; then pass "the monitor's check passes on boards, tags and the cube"; else
  fail "monitor exit $monitor_rc: $(tail -3 "$tmp/monitor.err")"
fi
for kind in 1 2 3; do
  if grep -q "\"target_id\":$kind" "$tmp/monitor.out"; then pass "target $kind arrived over LCM"; else
    fail "no pose of target $kind over LCM"
  fi
done
if [ "$daemon_rc" = 0 ]; then pass "the daemon stops cleanly"; else fail "daemon exit $daemon_rc"; fi
finish
