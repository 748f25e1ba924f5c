#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# edgetrack pose --annotate: a rendered board's picture comes back with the board's corners,
# axes and caption drawn on it, the picture's size, at the corners the ground truth projects to;
# a frame without the board gets its "not found" caption and nothing else.
source "$(dirname "$0")/lib.sh"
py=/usr/bin/python3
[ -x "$py" ] || py=python3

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
expect_exit 0 "render a board" -- "$EDGETRACK" render --config "$tmp/static.toml" --out "$tmp/r" --count 1
# A frame with nothing on it: the same picture's background.
"$py" - "$tmp/r/frame_000000.png" "$tmp/r/blank.png" <<'PY'
import sys
from PIL import Image
im = Image.open(sys.argv[1])
Image.new(im.mode, im.size, 120).save(sys.argv[2])
PY
expect_exit 0 "pose --annotate" -- "$EDGETRACK" pose --camera "$tmp/r/camera.yaml" --board 9x6:0.005 \
  --annotate "$tmp/ann" "$tmp/r/frame_000000.png" "$tmp/r/blank.png"
[ -f "$tmp/ann/frame_000000.png" ] && pass "annotated picture written" || fail "no $tmp/ann/frame_000000.png"
[ -f "$tmp/ann/blank.png" ] && pass "annotated blank picture written" || fail "no $tmp/ann/blank.png"

# The corners the ground truth projects to must have been drawn on; far from the board, the
# picture must be the input's; the blank frame gets a caption (top left) and nothing else.
if "$py" - "$tmp/r" "$tmp/ann" >"$tmp/cmp" 2>&1 <<'PY'; then
import json, re, sys
from PIL import Image
src, ann = sys.argv[1], sys.argv[2]
cam = open(f"{src}/camera.yaml").read()
k = [float(v) for v in re.search(r"camera_matrix:.*?data: \[([^\]]*)\]", cam, re.S).group(1).split(",")]
fx, cx, fy, cy = k[0], k[2], k[4], k[5]
t = json.loads(open(f"{src}/truth.jsonl").readline())["targets"][0]
w, x, y, z = t["orientation_wxyz"]
R = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
p = t["position_m"]
inp = Image.open(f"{src}/frame_000000.png").convert("RGB")
out = Image.open(f"{ann}/frame_000000.png").convert("RGB")
assert out.size == inp.size, f"size {out.size} != {inp.size}"
drawn = 0
pts = []
for j in range(6):
    for i in range(9):
        b = (i * 0.005, j * 0.005, 0.0)
        c = [sum(R[r][m] * b[m] for m in range(3)) + p[r] for r in range(3)]
        u, v = fx * c[0] / c[2] + cx, fy * c[1] / c[2] + cy
        pts.append((u, v))
        # The corner's circle passes within 3 px of it: some pixel of its 7x7 neighbourhood changed.
        changed = any(inp.getpixel((round(u) + du, round(v) + dv)) != out.getpixel((round(u) + du, round(v) + dv))
                      for du in range(-3, 4) for dv in range(-3, 4))
        drawn += changed
assert drawn == 54, f"only {drawn} of 54 corners drawn on"
# Far from the board (bottom right corner region) nothing changed.
far = [(xx, yy) for xx in range(1700, 1900, 7) for yy in range(900, 1060, 7)]
assert all(inp.getpixel(q) == out.getpixel(q) for q in far), "pixels far from the board changed"
blank_in = Image.open(f"{src}/blank.png").convert("RGB")
blank_out = Image.open(f"{ann}/blank.png").convert("RGB")
assert blank_out.size == blank_in.size
diff = [(xx, yy) for xx in range(0, 1920, 4) for yy in range(0, 1080, 4)
        if blank_in.getpixel((xx, yy)) != blank_out.getpixel((xx, yy))]
assert diff, "the blank frame has no caption"
assert max(yy for _, yy in diff) < 80, f"drawn below the caption line on a frame without a board: {max(diff, key=lambda d: d[1])}"
print(f"54 of 54 corners drawn on; the blank frame only captioned ({len(diff)} samples changed)")
PY
  pass "annotation at the projected corners: $(cat "$tmp/cmp")"
else
  fail "annotation: $(cat "$tmp/cmp")"
fi

# A JPEG input gets a JPEG; an unwritable folder exits 73 (EX_CANTCREAT) with a message.
"$py" -c "from PIL import Image; Image.open('$tmp/r/frame_000000.png').save('$tmp/r/frame.jpg', quality=95)"
expect_exit 0 "pose --annotate on a JPEG" -- "$EDGETRACK" pose --camera "$tmp/r/camera.yaml" \
  --board 9x6:0.005 --annotate "$tmp/ann" "$tmp/r/frame.jpg"
"$py" -c "from PIL import Image; im = Image.open('$tmp/ann/frame.jpg'); assert im.format == 'JPEG' and im.size == (1920, 1080)" \
  && pass "JPEG in, JPEG out" || fail "no decodable $tmp/ann/frame.jpg"
: >"$tmp/file"
expect_exit 73 "pose --annotate into a file" -- "$EDGETRACK" pose --camera "$tmp/r/camera.yaml" \
  --board 9x6:0.005 --annotate "$tmp/file/sub" "$tmp/r/frame_000000.png"
expect_in "$tmp/err" "--annotate" "the message names --annotate"
finish
