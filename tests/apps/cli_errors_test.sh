#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Bad configuration files are refused before the daemon starts, with the file, line and key named.
source "$(dirname "$0")/lib.sh"

good='[source]
kind = "sim"
[[target]]
id = 1
'
conf() { printf '%s' "$2" >"$tmp/$1.toml"; echo "$tmp/$1.toml"; }

f=$(conf good "$good")
expect_exit 0 "a good file passes --check-config" -- "$EDGETRACKD" --check-config "$f"
expect_in "$tmp/out" 'inner_corners = [9, 6]' "--check-config prints the effective configuration"

f=$(conf unknown "$good"'colour = "red"
')
expect_exit 78 "unknown key refused" -- "$EDGETRACKD" --config "$f"
expect_in "$tmp/err" "unknown.toml:5: target[0].colour: unknown key" "unknown key named with its line"

f=$(conf fx '[source]
kind = "sim"
[camera]
calibration = "cam.yaml"
[[target]]
id = 1
')
cat >"$tmp/cam.yaml" <<'YAML'
%YAML:1.0
---
image_width: 1920
image_height: 1080
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ -935.3, 0., 959.5, 0., 935.3, 539.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
YAML
expect_exit 78 "fx <= 0 in the calibration refused" -- "$EDGETRACKD" --config "$f"
expect_in "$tmp/err" "fx" "fx named"

f=$(conf nan "$good"'square_size_m = nan
')
expect_exit 78 "NaN refused" -- "$EDGETRACKD" --config "$f"
expect_in "$tmp/err" "target[0].square_size_m: must be a finite number" "NaN named"

f=$(conf zero "$good"'square_size_m = 0
')
expect_exit 78 "square size 0 refused" -- "$EDGETRACKD" --config "$f"
expect_in "$tmp/err" "target[0].square_size_m" "square size named"

f=$(conf symmetric "$good"'inner_corners = [8, 6]
')
expect_exit 78 "symmetric board refused" -- "$EDGETRACKD" --config "$f"
expect_in "$tmp/err" "180 degrees" "symmetric board explained"

f=$(conf syntax '[source
kind = ')
expect_exit 78 "TOML syntax error refused" -- "$EDGETRACKD" --config "$f"
expect_in "$tmp/err" "syntax.toml" "syntax error names the file"

expect_exit 78 "missing file refused" -- "$EDGETRACKD" --config "$tmp/nonexistent.toml"
expect_in "$tmp/err" "cannot open" "missing file explained"

f=$(conf url "$good"'[lcm]
url = "udpm://239.255.76.67:7667?tll=1"
')
expect_exit 78 "bad LCM url refused by --check-config" -- "$EDGETRACKD" --check-config "$f"
expect_in "$tmp/err" 'url.toml:6: lcm.url: "udpm://239.255.76.67:7667?tll=1": unknown udpm option' \
  "bad LCM url named with its line"

# Inputs bounded before they are parsed: deep nesting (toml11 recurses into it), and only a
# regular file of at most 1 MiB. `timeout` bounds a hang on a FIFO should that ever come back.
f=$(conf deep "$good"'x = '"$(printf '%*s' 6000 '' | tr ' ' '[')")
expect_exit 78 "6000 nested [ refused" -- "$EDGETRACKD" --check-config "$f"
expect_in "$tmp/err" "deep.toml:5: arrays and inline tables nested more than 32" "nesting named with its line"
mkfifo "$tmp/fifo.toml"
expect_exit 78 "a FIFO refused" -- timeout -k 5 20 "$EDGETRACKD" --check-config "$tmp/fifo.toml"
expect_in "$tmp/err" "fifo.toml: cannot read: is a FIFO" "FIFO explained"
expect_exit 78 "/dev/zero refused" -- timeout -k 5 20 "$EDGETRACKD" --check-config /dev/zero
expect_in "$tmp/err" "is a device" "device explained"
expect_exit 78 "a directory refused" -- "$EDGETRACKD" --check-config "$tmp"
expect_in "$tmp/err" "is a directory" "directory explained"

# A synthetic source with a calibration of another size never poses a frame: it is said once.
f=$(conf simsize '[source]
kind = "sim"
[source.sim]
width = 640
height = 480
[camera]
calibration = "cam.yaml"
[[target]]
id = 1
')
sed -i 's/-935.3/935.3/' "$tmp/cam.yaml"
expect_exit 0 "a sim calibration of another size still validates" -- "$EDGETRACKD" --check-config "$f"
expect_in "$tmp/err" "renders 640x480 but the calibration" "the size mismatch is logged"

expect_exit 64 "no --config is a usage error" -- "$EDGETRACKD"

expect_exit 0 "--version" -- "$EDGETRACKD" --version
expect_in "$tmp/out" "edgetrackd" "--version names the program"
finish
