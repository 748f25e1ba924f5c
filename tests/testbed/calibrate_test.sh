#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# edgetrack calibrate: recovers the synthetic camera within the test bed's targets, from rendered
# views and from a folder of images, and refuses bad input with a message and exit 65.
source "$(dirname "$0")/../apps/lib.sh"

expect_exit 0 "calibration preset (clean) meets the targets" -- \
  "$EDGETRACK" calibrate --preset calibration --out "$tmp/camera.yaml" --check \
  --save-images "$tmp/views"
cat "$tmp/out"
expect_in "$tmp/camera.yaml" "avg_reprojection_error" "camera YAML carries the RMS error"
expect_in "$tmp/camera.yaml" "camera_matrix" "camera YAML carries the camera matrix"
expect_in "$tmp/out" "met    fx within 0.1 %" "fx target reported"

expect_exit 0 "a folder of images calibrates" -- \
  "$EDGETRACK" calibrate --images "$tmp/views" --board 9x6:0.005 --out "$tmp/from_folder.yaml"
expect_in "$tmp/from_folder.yaml" "image_width: 1920" "image size written"

mkdir -p "$tmp/empty" "$tmp/few" "$tmp/blank" "$tmp/mixed" "$tmp/junk"
expect_exit 65 "an empty folder is refused" -- "$EDGETRACK" calibrate --images "$tmp/empty"
expect_in "$tmp/err" "holds no images" "empty folder: message"

cp "$tmp/views/view_000.png" "$tmp/views/view_001.png" "$tmp/views/view_002.png" "$tmp/few/"
expect_exit 65 "three views are too few" -- "$EDGETRACK" calibrate --images "$tmp/few"
expect_in "$tmp/err" "at least" "too few views: message"

for i in 1 2; do { printf 'P5\n64 48\n255\n'; head -c 3072 /dev/zero; } >"$tmp/blank/b$i.pgm"; done
expect_exit 65 "views without a board are refused" -- "$EDGETRACK" calibrate --images "$tmp/blank"
expect_in "$tmp/err" "found in none" "no board: message"

cp "$tmp/views/view_000.png" "$tmp/mixed/"
cp "$tmp/blank/b1.pgm" "$tmp/mixed/z.pgm"
expect_exit 65 "mixed image sizes are refused" -- "$EDGETRACK" calibrate --images "$tmp/mixed"
expect_in "$tmp/err" "one resolution" "mixed sizes: message"

echo "not an image" >"$tmp/junk/a.png"
expect_exit 65 "an unreadable image is refused" -- "$EDGETRACK" calibrate --images "$tmp/junk"
expect_exit 64 "no source is a usage error" -- "$EDGETRACK" calibrate
finish
